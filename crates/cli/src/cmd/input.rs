//! Checks shared by the subcommands on what the user passes: output paths and mesh sizes.

use std::path::{Path, PathBuf};

use anyhow::bail;
use arthro_geometry::{LengthUnit, TriMesh, check_knee_size};

/// The absolute, symlink-resolved form of `path` if it (or, for a file not yet there, its
/// folder) exists.
fn resolved(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Some(p);
    }
    let name = path.file_name()?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(dir.canonicalize().ok()?.join(name))
}

/// Refuses, before any work is done, an output that is one of the inputs or that exists and is
/// not a writable regular file (a symbolic link, directory, device or read-only file).
pub fn check_output(output: &Path, inputs: &[&Path]) -> anyhow::Result<()> {
    let out = resolved(output);
    for input in inputs {
        if out.is_some() && resolved(input) == out {
            bail!(
                "the output {} is the input {}: refusing to overwrite an input; choose another output",
                output.display(),
                input.display()
            );
        }
    }
    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        bail!(
            "cannot write the output {}: the folder {} does not exist",
            output.display(),
            dir.display()
        );
    }
    arthro_data::check_output_path(output)?;
    Ok(())
}

/// Refuses a mesh whose size is implausible for a knee component in the unit it was read in,
/// unless `allow_any_size`; names the file, the unit and the size.
pub fn check_mesh_size(
    mesh: &TriMesh,
    unit: LengthUnit,
    path: &Path,
    allow_any_size: bool,
) -> anyhow::Result<()> {
    if allow_any_size {
        return Ok(());
    }
    if let Err(e) = check_knee_size(mesh, unit) {
        bail!(
            "{}: {e} (pass --allow-any-size if the size is intended)",
            path.display()
        );
    }
    Ok(())
}

/// An OpenSim storage header named `name` that says which arthro wrote the file: its version
/// and the git commit when the build knew it (`ARTHRO_GIT_COMMIT`, else `unknown`). The
/// commands that write `.sto` files add their own lines after these.
pub fn provenance_header(name: &str) -> arthro_data::StorageHeader {
    let mut h = arthro_musculo::motion::sto_header(name);
    h.extra.push((
        "arthro_version".into(),
        env!("CARGO_PKG_VERSION").to_string(),
    ));
    h.extra.push((
        "arthro_git_commit".into(),
        option_env!("ARTHRO_GIT_COMMIT")
            .unwrap_or("unknown")
            .to_string(),
    ));
    h
}
