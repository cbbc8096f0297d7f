//! One module per command.

pub mod codegen;
pub mod comfort;
pub mod derive;
pub mod frf;
pub mod modes;
