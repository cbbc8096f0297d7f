//! One module per command.

pub mod derive;
pub mod modes;
