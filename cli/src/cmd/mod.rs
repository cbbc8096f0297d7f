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
/// [`check_output`] for a plot file, after its name: an extension other than `.svg` or
/// `.png` is a usage error (exit 2), found before any number is computed.
pub(crate) fn check_plot(
    path: Option<&std::path::Path>,
    force: bool,
) -> Result<(), crate::common::Failure> {
    if let Some(p) = path {
        sprung_analysis::plot::ImageFormat::of(p)
            .map_err(|e| crate::common::Failure::usage(e.to_string()))?;
    }
    check_output(path, force)
}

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
