//! What every study shares: the solver settings, the progress bar, the figures' canvas, the
//! verdict of a claim and the one atomic file writer.

use arthro::scenarios::SolverOptions;
use std::path::Path;

use indicatif::{ProgressBar, ProgressStyle};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::Error;
use std::path::PathBuf;

/// The studies' solver settings: residual tolerances 1e-2 N and 1 N*mm per radian (three orders
/// of magnitude below the load errors of the trials, tens of N), 200 iterations per attempt.
/// datasets-synthetic's truth model uses the same tolerances.
pub fn solver_options() -> SolverOptions {
    SolverOptions {
        max_iterations: 200,
        force_tolerance: 1e-2,
        moment_tolerance: 1.0,
        ..SolverOptions::default()
    }
}

/// A progress bar over `len` simulations labelled `message`, or a hidden one when `enabled`
/// is false (`--no-progress`).
pub fn progress_bar(len: usize, message: &str, enabled: bool) -> ProgressBar {
    if !enabled {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{msg} [{elapsed_precise}] {bar:40} {pos}/{len} simulations")
    {
        bar.set_style(style);
    }
    bar.set_message(message.to_string());
    bar
}

/// The mapping of a plotting backend's message to [`Error::Plot`] for the figure `file`.
pub fn plot_error(file: &str) -> impl Fn(String) -> Error + '_ {
    move |message| Error::Plot {
        file: file.to_string(),
        message,
    }
}

/// A white SVG canvas of `size` pixels drawing into `svg` with `title` on top (20 px
/// sans-serif): the drawing area below the title. `file` names the figure in errors; once the
/// figure is presented, write `svg` with [`write_file`].
///
/// # Errors
/// [`Error::Plot`] if the backend cannot draw.
pub fn titled_canvas<'a>(
    svg: &'a mut String,
    size: (u32, u32),
    title: &str,
    file: &str,
) -> Result<DrawingArea<SVGBackend<'a>, Shift>, Error> {
    let e = plot_error(file);
    let root = svg_canvas(svg, size);
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    root.titled(title, ("sans-serif", 20))
        .map_err(|x| e(x.to_string()))
}

/// The word for a claim checked against our numbers: `holds` or `does not hold`.
pub fn verdict(holds: bool) -> &'static str {
    if holds { "holds" } else { "does not hold" }
}

/// An SVG canvas of `size` pixels drawing into `svg` (a figure is drawn into memory
/// and written with [`write_file`] once complete, so a failed or interrupted run never leaves
/// half a figure, and an output that is not a regular file is refused as for the tables).
pub fn svg_canvas(svg: &mut String, size: (u32, u32)) -> DrawingArea<SVGBackend<'_>, Shift> {
    SVGBackend::with_string(svg, size).into_drawing_area()
}

/// Writes `text` to `out/name` atomically (arthro-data's [`arthro::data::write_text_atomic`]),
/// the one way the studies write their tables and reports. An existing `out/name` that is not
/// a regular file (a directory, a symbolic link, a device) is refused rather than replaced.
///
/// # Errors
/// [`Error::Io`] for a refused or unwritable path.
pub fn write_file(out: &Path, name: &str, text: &str) -> Result<PathBuf, Error> {
    let path = out.join(name);
    if let Ok(meta) = std::fs::symlink_metadata(&path)
        && !meta.file_type().is_file()
    {
        return Err(Error::io(
            &path,
            std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "exists and is not a regular file; not replacing it",
            ),
        ));
    }
    arthro::data::write_text_atomic(&path, text)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_file_writes_atomically_and_refuses_a_path_that_is_not_a_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = write_file(dir.path(), "t.csv", "a,b\n").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "a,b\n");
        std::fs::create_dir(dir.path().join("d.csv")).unwrap();
        let e = write_file(dir.path(), "d.csv", "x").unwrap_err();
        assert!(e.to_string().contains("d.csv"), "{e}");
        assert!(dir.path().join("d.csv").is_dir());
    }

    #[test]
    fn a_figure_is_drawn_in_memory_and_written_whole_or_not_at_all() {
        let mut svg = String::new();
        {
            let root = titled_canvas(&mut svg, (120, 80), "t", "f.svg").unwrap();
            root.present().unwrap();
        }
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{svg}"
        );
        let dir = tempfile::tempdir().unwrap();
        // A symbolic link at the figure's path is refused and left as it is.
        let target = dir.path().join("elsewhere.svg");
        std::fs::write(&target, "keep").unwrap();
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&target, dir.path().join("f.svg")).unwrap();
            assert!(write_file(dir.path(), "f.svg", &svg).is_err());
            assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
            std::fs::remove_file(dir.path().join("f.svg")).unwrap();
        }
        let p = write_file(dir.path(), "f.svg", &svg).unwrap();
        assert_eq!(std::fs::read_to_string(p).unwrap(), svg);
    }
}
