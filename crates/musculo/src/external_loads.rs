//! OpenSim `ExternalLoads` files: `ExternalForce`s applied to bodies, their data from a `.mot`.

use std::path::Path;

use arthro_data::{Trial, read_storage};
use nalgebra::Vector3;
use roxmltree::Document;

use crate::error::{MusculoError, Result};
use crate::model::Model;
use crate::osim::xml::{Ctx, child, elements, name_of, objects};

/// One `ExternalForce`: a force (and torque) from data columns applied at a point of a body.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalForce {
    /// Name.
    pub name: String,
    /// The body it acts on.
    pub body: usize,
    /// The body whose frame the force and torque are expressed in.
    pub force_expressed_in: usize,
    /// The body whose frame the point is expressed in.
    pub point_expressed_in: usize,
    /// Indices of the force's x, y, z columns in [`ExternalLoads::data`] (N).
    pub force_columns: [usize; 3],
    /// Point columns (m), if given (else the body's origin).
    pub point_columns: Option<[usize; 3]>,
    /// Torque columns (N m), if given.
    pub torque_columns: Option<[usize; 3]>,
}

/// An `ExternalLoads` file with its data.
#[derive(Debug, Clone)]
pub struct ExternalLoads {
    /// The forces.
    pub forces: Vec<ExternalForce>,
    /// The data file (time and columns).
    pub data: Trial,
}

/// Force, point and torque of one external force at one time, in ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AppliedLoad {
    /// The body.
    pub body: usize,
    /// Force in ground, N.
    pub force: Vector3<f64>,
    /// Point of application in ground (m).
    pub point: Vector3<f64>,
    /// Torque in ground, N m.
    pub torque: Vector3<f64>,
}

impl ExternalLoads {
    /// Reads an `ExternalLoads` XML file and its `datafile` (relative to the XML file's folder).
    ///
    /// # Errors
    /// [`MusculoError::Io`], [`MusculoError::Xml`]; [`MusculoError::Element`] for a body not in
    /// the model or a column not in the data; [`MusculoError::Data`] for a bad data file.
    pub fn read(model: &Model, path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| MusculoError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let doc = Document::parse(&text).map_err(|e| MusculoError::Xml {
            path: path.to_path_buf(),
            line: e.pos().row,
            message: e.to_string(),
        })?;
        let ctx = Ctx::new(path, &doc);
        let root = doc.root_element();
        let el = if root.tag_name().name() == "ExternalLoads" {
            root
        } else {
            child(root, "ExternalLoads")
                .ok_or_else(|| ctx.err(root, "no <ExternalLoads> element"))?
        };
        let datafile = ctx
            .text(el, "datafile")
            .filter(|s| !s.is_empty())
            .ok_or_else(|| ctx.err(el, "missing <datafile>"))?;
        let data_path = path.parent().unwrap_or(Path::new("")).join(datafile);
        let (_, data) = read_storage(&data_path)?;
        let body = |node, tag: &str| -> Result<usize> {
            let name = ctx.text(node, tag).unwrap_or("ground");
            model
                .body_index(name)
                .ok_or_else(|| ctx.err(node, format!("{tag} `{name}` is not a body of the model")))
        };
        let columns = |node, tag: &str, suffix: &str| -> Result<Option<[usize; 3]>> {
            let Some(id) = ctx.text(node, tag).filter(|s| !s.is_empty()) else {
                return Ok(None);
            };
            let mut out = [0; 3];
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                let name = format!("{id}{suffix}{axis}");
                out[k] = data
                    .channels()
                    .iter()
                    .position(|c| c.name() == name)
                    .ok_or_else(|| {
                        ctx.err(
                            node,
                            format!("column `{name}` is not in {}", data_path.display()),
                        )
                    })?;
            }
            Ok(Some(out))
        };
        let mut forces = Vec::new();
        for f in objects(el) {
            if f.tag_name().name() != "ExternalForce" {
                return Err(ctx.err(f, "only ExternalForce is read"));
            }
            for c in elements(f) {
                let tag = c.tag_name().name();
                if !matches!(
                    tag,
                    "applied_to_body"
                        | "force_expressed_in_body"
                        | "point_expressed_in_body"
                        | "force_identifier"
                        | "point_identifier"
                        | "torque_identifier"
                        | "data_source_name"
                        | "isDisabled"
                        | "appliesForce"
                ) {
                    return Err(ctx.err(c, "property of ExternalForce not understood"));
                }
            }
            let force_columns = columns(f, "force_identifier", "")?
                .ok_or_else(|| ctx.err(f, "missing <force_identifier>"))?;
            forces.push(ExternalForce {
                name: name_of(f).to_string(),
                body: body(f, "applied_to_body")?,
                force_expressed_in: body(f, "force_expressed_in_body")?,
                point_expressed_in: body(f, "point_expressed_in_body")?,
                force_columns,
                point_columns: columns(f, "point_identifier", "")?,
                torque_columns: columns(f, "torque_identifier", "")?,
            });
        }
        Ok(Self { forces, data })
    }

    /// Every force at time `t` (s), the data interpolated linearly between samples (exact at
    /// the samples, where OpenSim's spline of the data passes too). Force and torque are
    /// returned in ground using the body poses of `kin`.
    pub fn at(&self, t: f64, kin: &crate::kinematics::Kinematics) -> Vec<AppliedLoad> {
        let time = self.data.time_s();
        let i = time
            .partition_point(|&x| x <= t)
            .clamp(1, time.len().max(2) - 1);
        let (i0, i1) = (i - 1, i.min(time.len() - 1));
        let w = if i1 > i0 {
            ((t - time[i0]) / (time[i1] - time[i0])).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let ch = self.data.channels();
        let value = |c: usize| {
            let v = ch[c].values();
            v[i0] + w * (v[i1] - v[i0])
        };
        let vec = |cols: [usize; 3]| Vector3::new(value(cols[0]), value(cols[1]), value(cols[2]));
        self.forces
            .iter()
            .map(|f| {
                let rot_f = kin.body_pose(f.force_expressed_in).rotation;
                AppliedLoad {
                    body: f.body,
                    force: rot_f * vec(f.force_columns),
                    point: match f.point_columns {
                        Some(c) => {
                            let p = vec(c);
                            (kin.body_pose(f.point_expressed_in) * nalgebra::Point3::from(p)).coords
                        }
                        None => kin.body_pose(f.body).translation.vector,
                    },
                    torque: f
                        .torque_columns
                        .map_or(Vector3::zeros(), |c| rot_f * vec(c)),
                }
            })
            .collect()
    }
}
