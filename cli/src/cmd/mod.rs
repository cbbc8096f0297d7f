//! One module per command.

pub mod codegen;
pub mod derive;
pub mod frf;
pub mod modes;
