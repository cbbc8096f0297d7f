//! One module per command.

pub mod derive;
pub mod frf;
pub mod modes;
