//! One integration-test binary for the workspace, split into modules.

mod common;
mod derive;
