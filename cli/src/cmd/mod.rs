//! One module per command.

pub mod codegen;
pub mod comfort;
pub mod derive;
pub mod fmu;
pub mod frf;
pub mod modes;
pub mod report;
pub mod road;
pub mod simulate;
pub mod stepinfo;
pub mod sweep;
