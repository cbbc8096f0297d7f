//! One module per command.

pub mod derive;
