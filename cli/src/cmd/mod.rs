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

/// Refuses, before a command does its work, an output file that the one write path
/// ([`sprung_write::write`]) would refuse: an existing file without `--force`, and a link,
/// a folder or a special file (a FIFO, a device) whatever `--force` says.
pub(crate) fn check_output(
    path: Option<&std::path::Path>,
    force: bool,
) -> Result<(), crate::common::Failure> {
    match path {
        Some(p) => {
            sprung_write::check(p, force).map_err(|e| crate::common::Failure::input(e.to_string()))
        }
        None => Ok(()),
    }
}
