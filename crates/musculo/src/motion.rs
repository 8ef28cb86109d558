//! Coordinate trajectories from OpenSim `.mot`/`.sto` files, and path lengths and moment arms
//! over them.
//!
//! Columns are matched to coordinates by name (`knee_flex_r`) or by full path
//! (`/jointset/knee_r/knee_flex_r` or `/jointset/knee_r/knee_flex_r/value`); coordinates
//! without a column keep their defaults. With `inDegrees=yes`, rotational coordinates are
//! converted to radians, as OpenSim converts them (coupled and translational ones are not).

use std::path::Path;

use arthro_data::{StorageFormat, StorageHeader, Trial, read_storage};

use crate::error::{MusculoError, Result};
use crate::kinematics::Kinematics;
use crate::model::{Model, MotionType};
use crate::path::{PathPass, WrapSolver};

/// Coordinate values over time, SI (radians, metres).
#[derive(Debug, Clone, PartialEq)]
pub struct CoordinateTrajectory {
    /// Time of each frame, s.
    pub time: Vec<f64>,
    /// One full coordinate vector per frame (in [`Model::coordinates`] order).
    pub frames: Vec<Vec<f64>>,
    /// Coordinates that had no column (held at their defaults).
    pub defaulted: Vec<usize>,
    /// Columns that named no coordinate of the model.
    pub unmatched_columns: Vec<String>,
}

impl CoordinateTrajectory {
    /// Reads an OpenSim coordinates file for `model`.
    ///
    /// # Errors
    /// [`MusculoError::Data`] for a file that does not read as a storage file.
    pub fn read(model: &Model, path: impl AsRef<Path>) -> Result<Self> {
        let (header, trial) = read_storage(path)?;
        Ok(Self::from_storage(model, &header, &trial))
    }

    /// From an already read storage file.
    pub fn from_storage(model: &Model, header: &StorageHeader, trial: &Trial) -> Self {
        let degrees = header.in_degrees == Some(true);
        let n = trial.len();
        let mut frames = vec![model.default_coordinates(); n];
        let mut seen = vec![false; model.coordinates.len()];
        let mut unmatched_columns = Vec::new();
        for ch in trial.channels() {
            let name = ch.name();
            let key = name.strip_suffix("/value").unwrap_or(name);
            let Some(c) = model.coordinate_index(key) else {
                unmatched_columns.push(name.to_string());
                continue;
            };
            seen[c] = true;
            let scale = if degrees && model.coordinates[c].motion_type == MotionType::Rotational {
                std::f64::consts::PI / 180.0
            } else {
                1.0
            };
            for (f, v) in frames.iter_mut().zip(ch.values()) {
                f[c] = v * scale;
            }
        }
        Self {
            time: trial.time_s().to_vec(),
            frames,
            defaulted: (0..seen.len()).filter(|&i| !seen[i]).collect(),
            unmatched_columns,
        }
    }
}

/// Lengths of every path (one column per muscle and ligament, m) and moment arms about each
/// coordinate in `about` (one table per coordinate, one column per muscle, m) over a
/// trajectory, as OpenSim's `MuscleAnalysis` names its columns (bare component names).
#[derive(Debug, Clone, PartialEq)]
pub struct PathTables {
    /// Lengths of all paths, in [`Model::paths`] order.
    pub lengths: Trial,
    /// Moment arms of the muscles, one table per coordinate asked for.
    pub moment_arms: Vec<(String, Trial)>,
    /// Frames at which some path had a wrap that was not evaluated.
    pub frames_with_skipped_wraps: usize,
}

/// Evaluates [`PathTables`] over `traj`.
///
/// # Errors
/// [`MusculoError::UnknownName`] for a coordinate of `about` not in the model;
/// [`MusculoError::InvalidInput`] for a frame with non-finite values or a time base that does
/// not increase.
pub fn path_tables(
    model: &Model,
    traj: &CoordinateTrajectory,
    about: &[String],
    wraps: &dyn WrapSolver,
) -> Result<PathTables> {
    let coords: Vec<usize> = about
        .iter()
        .map(|n| {
            model
                .coordinate_index(n)
                .ok_or_else(|| MusculoError::UnknownName {
                    kind: "coordinate",
                    name: n.clone(),
                })
        })
        .collect::<Result<_>>()?;
    let np = model.paths.len();
    let mut lengths = vec![Vec::with_capacity(traj.time.len()); np];
    let muscle_paths: Vec<usize> = model.muscles.iter().map(|m| m.path).collect();
    let mut arms =
        vec![vec![Vec::with_capacity(traj.time.len()); muscle_paths.len()]; coords.len()];
    let mut skipped = 0;
    for q in &traj.frames {
        let kin = Kinematics::new(model, q)?;
        let mut pass = PathPass::new(&kin, &coords);
        let mut any_skipped = false;
        for (p, path) in model.paths.iter().enumerate() {
            let (eval, a) = pass.length_and_moment_arms(path, wraps);
            any_skipped |= eval.wraps_skipped;
            lengths[p].push(eval.length);
            if let Some(m) = muscle_paths.iter().position(|&mp| mp == p) {
                for (k, &v) in a.iter().enumerate() {
                    arms[k][m].push(v);
                }
            }
        }
        skipped += usize::from(any_skipped);
    }
    let table = |names: Vec<&str>, cols: Vec<Vec<f64>>| -> Result<Trial> {
        let mut t = Trial::new(traj.time.clone())?;
        for (n, c) in names.into_iter().zip(cols) {
            t.push_channel(n, "m", c)?;
        }
        Ok(t)
    };
    let lengths = table(model.path_names().collect(), lengths)?;
    let moment_arms = about
        .iter()
        .zip(arms)
        .map(|(n, cols)| {
            Ok((
                n.clone(),
                table(
                    model.muscles.iter().map(|m| m.name.as_str()).collect(),
                    cols,
                )?,
            ))
        })
        .collect::<Result<_>>()?;
    Ok(PathTables {
        lengths,
        moment_arms,
        frames_with_skipped_wraps: skipped,
    })
}

/// The header OpenSim 4 writes for an analysis result (`inDegrees=no`).
pub fn sto_header(name: &str) -> StorageHeader {
    StorageHeader::new(StorageFormat::OpenSim4, name, false)
}
