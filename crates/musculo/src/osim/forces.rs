//! Forces (muscles, ligaments, springs, actuators, articular contact), their geometry paths,
//! wrap objects and contact meshes.

use nalgebra::Vector3;
use roxmltree::Node;

use super::Builder;
use super::xml::{child, elements, name_of, objects};
use crate::error::Result;
use crate::model::{
    ArticularContact, ContactMesh, CoordinateActuator, GeometryPath, Ligament, Muscle, MuscleModel,
    PathPoint, PathPointKind, PathWrap, Quadrant, SpringGeneralizedForce, WrapObject, WrapShape,
};
use crate::muscle_curves::{ActiveForceLengthCurve, FiberForceLengthCurve};

impl<'c, 'a, 'i> Builder<'c, 'a, 'i> {
    pub(super) fn wrap_object_set(&mut self, set: Node<'a, 'i>, frame: usize) -> Result<()> {
        for w in objects(set) {
            let tag = w.tag_name().name();
            let common = ["active", "xyz_body_rotation", "translation", "quadrant"];
            let shape = match tag {
                "WrapCylinder" => {
                    self.ctx
                        .check_children(w, tag, &[&common[..], &["radius", "length"]].concat());
                    WrapShape::Cylinder {
                        radius: self.ctx.f64_req(w, "radius")?,
                        length: self.ctx.f64_or(w, "length", 1.0)?,
                    }
                }
                "WrapEllipsoid" => {
                    self.ctx
                        .check_children(w, tag, &[&common[..], &["dimensions"]].concat());
                    WrapShape::Ellipsoid {
                        dimensions: self.ctx.vec3_or(
                            w,
                            "dimensions",
                            Vector3::new(-1.0, -1.0, -1.0),
                        )?,
                    }
                }
                "WrapSphere" => {
                    self.ctx
                        .check_children(w, tag, &[&common[..], &["radius"]].concat());
                    WrapShape::Sphere {
                        radius: self.ctx.f64_req(w, "radius")?,
                    }
                }
                "WrapTorus" => {
                    self.ctx.note(
                        "WrapTorus".into(),
                        w,
                        "read, but paths never wrap over it (OpenSim's torus algorithm is not implemented)",
                    );
                    self.ctx.check_children(
                        w,
                        tag,
                        &[&common[..], &["inner_radius", "outer_radius"]].concat(),
                    );
                    WrapShape::Torus {
                        inner_radius: self.ctx.f64_req(w, "inner_radius")?,
                        outer_radius: self.ctx.f64_req(w, "outer_radius")?,
                    }
                }
                _ => {
                    self.ctx
                        .note(tag.to_string(), w, "wrap object type not read");
                    continue;
                }
            };
            let quadrant = match self.ctx.text(w, "quadrant").unwrap_or("all") {
                "all" | "" => Quadrant::All,
                "x" | "+x" => Quadrant::PosX,
                "-x" => Quadrant::NegX,
                "y" | "+y" => Quadrant::PosY,
                "-y" => Quadrant::NegY,
                "z" | "+z" => Quadrant::PosZ,
                "-z" => Quadrant::NegZ,
                q => {
                    return Err(self.ctx.err(
                        w,
                        format!("quadrant `{q}` is not all, +x, -x, +y, -y, +z or -z"),
                    ));
                }
            };
            if self.model.wrap_objects.iter().any(|o| o.name == name_of(w)) {
                return Err(self.ctx.err(w, "a second wrap object with this name"));
            }
            self.model.wrap_objects.push(WrapObject {
                name: name_of(w).to_string(),
                frame,
                in_frame: self.ctx.pose(w, "translation", "xyz_body_rotation")?,
                quadrant,
                active: self.ctx.bool_or(w, "active", true)?,
                shape,
            });
        }
        Ok(())
    }

    pub(super) fn forces(&mut self, set: Node<'a, 'i>) -> Result<()> {
        let defaults = self.defaults_of(set);
        for f in objects(set) {
            let tag = f.tag_name().name();
            match tag {
                "Millard2012EquilibriumMuscle" | "Thelen2003Muscle" => self.muscle(
                    f,
                    defaults
                        .iter()
                        .find(|d| d.tag_name().name() == tag)
                        .copied(),
                )?,
                "Blankevoort1991Ligament" => self.ligament(f)?,
                "SpringGeneralizedForce" => {
                    self.ctx.check_children(
                        f,
                        tag,
                        &[
                            "appliesForce",
                            "coordinate",
                            "stiffness",
                            "rest_length",
                            "viscosity",
                        ],
                    );
                    let coordinate = self.coordinate_ref(f, "coordinate")?;
                    self.model.springs.push(SpringGeneralizedForce {
                        name: name_of(f).into(),
                        coordinate,
                        stiffness: self.ctx.f64_or(f, "stiffness", 0.0)?,
                        rest_length: self.ctx.f64_or(f, "rest_length", 0.0)?,
                        viscosity: self.ctx.f64_or(f, "viscosity", 0.0)?,
                    });
                }
                "CoordinateActuator" => {
                    self.ctx.check_children(
                        f,
                        tag,
                        &[
                            "appliesForce",
                            "coordinate",
                            "optimal_force",
                            "min_control",
                            "max_control",
                        ],
                    );
                    let coordinate = self.coordinate_ref(f, "coordinate")?;
                    self.model.actuators.push(CoordinateActuator {
                        name: name_of(f).into(),
                        coordinate,
                        optimal_force: self.ctx.f64_or(f, "optimal_force", 1.0)?,
                        control_range: [
                            self.ctx.f64_or(f, "min_control", f64::NEG_INFINITY)?,
                            self.ctx.f64_or(f, "max_control", f64::INFINITY)?,
                        ],
                    });
                }
                "Smith2018ArticularContactForce" => self.articular_contact(f)?,
                _ => self.ctx.note(tag.to_string(), f, "force type not read"),
            }
        }
        if let Some(g) = child(set, "groups") {
            for o in elements(g) {
                self.ctx
                    .note("ForceSet/groups".into(), o, "force groups are not read");
            }
        }
        Ok(())
    }

    /// Default objects of the model's `<defaults>` (OpenSim fills missing properties from them).
    fn defaults_of(&self, forceset: Node<'a, 'i>) -> Vec<Node<'a, 'i>> {
        let model = forceset.parent().unwrap_or(forceset);
        child(model, "defaults")
            .map(|d| elements(d).collect())
            .unwrap_or_default()
    }

    fn coordinate_ref(&self, f: Node<'a, 'i>, tag: &str) -> Result<usize> {
        let name = self
            .ctx
            .text(f, tag)
            .ok_or_else(|| self.ctx.err(f, format!("missing <{tag}>")))?;
        let name = name
            .trim_start_matches("../")
            .rsplit('/')
            .next()
            .unwrap_or(name);
        self.model.coordinate_index(name).ok_or_else(|| {
            self.ctx
                .err(f, format!("coordinate `{name}` is not in the model"))
        })
    }

    fn muscle(&mut self, f: Node<'a, 'i>, defaults: Option<Node<'a, 'i>>) -> Result<()> {
        let tag = f.tag_name().name();
        let known = [
            "appliesForce",
            "GeometryPath",
            "max_isometric_force",
            "optimal_fiber_length",
            "tendon_slack_length",
            "pennation_angle_at_optimal",
            "ActiveForceLengthCurve",
            "FiberForceLengthCurve",
        ];
        self.ctx.check_children(f, tag, &known);
        let prop = |b: &Self, t: &str, dflt: f64| -> Result<f64> {
            if child(f, t).is_some() {
                b.ctx.f64_req(f, t)
            } else if let Some(d) = defaults.filter(|d| child(*d, t).is_some()) {
                b.ctx.f64_req(d, t)
            } else {
                Ok(dflt)
            }
        };
        let path = self.geometry_path(f)?;
        let muscle = Muscle {
            name: name_of(f).into(),
            model: if tag == "Thelen2003Muscle" {
                MuscleModel::Thelen2003
            } else {
                MuscleModel::Millard2012Equilibrium
            },
            max_isometric_force: prop(self, "max_isometric_force", 1000.0)?,
            optimal_fiber_length: prop(self, "optimal_fiber_length", 0.1)?,
            tendon_slack_length: prop(self, "tendon_slack_length", 0.2)?,
            pennation_angle_at_optimal: prop(self, "pennation_angle_at_optimal", 0.0)?,
            active_force_length: self.active_force_length(f)?,
            fiber_force_length: self.fiber_force_length(f)?,
            applies_force: self.ctx.bool_or(f, "appliesForce", true)?,
            path,
        };
        self.model.muscles.push(muscle);
        Ok(())
    }

    /// A muscle's `ActiveForceLengthCurve` (OpenSim's defaults for what it leaves out).
    fn active_force_length(&mut self, f: Node<'a, 'i>) -> Result<ActiveForceLengthCurve> {
        let d = ActiveForceLengthCurve::default();
        let Some(c) = child(f, "ActiveForceLengthCurve") else {
            return Ok(d);
        };
        self.ctx.check_children(
            c,
            "ActiveForceLengthCurve",
            &[
                "min_norm_active_fiber_length",
                "transition_norm_fiber_length",
                "max_norm_active_fiber_length",
                "shallow_ascending_slope",
                "minimum_value",
            ],
        );
        Ok(ActiveForceLengthCurve {
            min_norm_active_fiber_length: self.ctx.f64_or(
                c,
                "min_norm_active_fiber_length",
                d.min_norm_active_fiber_length,
            )?,
            transition_norm_fiber_length: self.ctx.f64_or(
                c,
                "transition_norm_fiber_length",
                d.transition_norm_fiber_length,
            )?,
            max_norm_active_fiber_length: self.ctx.f64_or(
                c,
                "max_norm_active_fiber_length",
                d.max_norm_active_fiber_length,
            )?,
            shallow_ascending_slope: self.ctx.f64_or(
                c,
                "shallow_ascending_slope",
                d.shallow_ascending_slope,
            )?,
            minimum_value: self.ctx.f64_or(c, "minimum_value", d.minimum_value)?,
        })
    }

    /// A muscle's `FiberForceLengthCurve` (OpenSim's defaults for what it leaves out).
    fn fiber_force_length(&mut self, f: Node<'a, 'i>) -> Result<FiberForceLengthCurve> {
        let d = FiberForceLengthCurve::default();
        let Some(c) = child(f, "FiberForceLengthCurve") else {
            return Ok(d);
        };
        self.ctx.check_children(
            c,
            "FiberForceLengthCurve",
            &[
                "strain_at_zero_force",
                "strain_at_one_norm_force",
                "stiffness_at_low_force",
                "stiffness_at_one_norm_force",
                "curviness",
            ],
        );
        let optional = |b: &Self, t: &str| -> Result<Option<f64>> {
            child(c, t).map(|_| b.ctx.f64_req(c, t)).transpose()
        };
        Ok(FiberForceLengthCurve {
            strain_at_zero_force: self.ctx.f64_or(
                c,
                "strain_at_zero_force",
                d.strain_at_zero_force,
            )?,
            strain_at_one_norm_force: self.ctx.f64_or(
                c,
                "strain_at_one_norm_force",
                d.strain_at_one_norm_force,
            )?,
            stiffness_at_low_force: optional(self, "stiffness_at_low_force")?,
            stiffness_at_one_norm_force: optional(self, "stiffness_at_one_norm_force")?,
            curviness: optional(self, "curviness")?,
        })
    }

    fn ligament(&mut self, f: Node<'a, 'i>) -> Result<()> {
        self.ctx.check_children(
            f,
            "Blankevoort1991Ligament",
            &[
                "appliesForce",
                "GeometryPath",
                "linear_stiffness",
                "slack_length",
                "transition_strain",
                "damping_coefficient",
            ],
        );
        let path = self.geometry_path(f)?;
        let lig = Ligament {
            name: name_of(f).into(),
            linear_stiffness: self.ctx.f64_req(f, "linear_stiffness")?,
            slack_length: self.ctx.f64_req(f, "slack_length")?,
            transition_strain: self.ctx.f64_or(f, "transition_strain", 0.06)?,
            damping_coefficient: self.ctx.f64_or(f, "damping_coefficient", 0.003)?,
            applies_force: self.ctx.bool_or(f, "appliesForce", true)?,
            path,
        };
        self.model.ligaments.push(lig);
        Ok(())
    }

    fn geometry_path(&mut self, owner: Node<'a, 'i>) -> Result<usize> {
        let name = name_of(owner).to_string();
        let gp = child(owner, "GeometryPath")
            .ok_or_else(|| self.ctx.err(owner, "missing <GeometryPath>"))?;
        self.ctx.check_children(
            gp,
            "GeometryPath",
            &["PathPointSet", "PathWrapSet", "default_color"],
        );
        let owner_path = format!("/forceset/{name}/geometrypath");
        let mut points = Vec::new();
        if let Some(set) = child(gp, "PathPointSet") {
            for p in objects(set) {
                points.push(self.path_point(p, &owner_path)?);
            }
        }
        if points.len() < 2 {
            return Err(self.ctx.err(gp, "a path needs at least two points"));
        }
        let mut wraps = Vec::new();
        if let Some(set) = child(gp, "PathWrapSet") {
            for w in objects(set) {
                if w.tag_name().name() != "PathWrap" {
                    self.ctx
                        .note(w.tag_name().name().into(), w, "path wrap type not read");
                    continue;
                }
                self.ctx
                    .check_children(w, "PathWrap", &["wrap_object", "method", "range"]);
                let obj = self.ctx.text(w, "wrap_object").unwrap_or("");
                let wrap_object = self
                    .model
                    .wrap_objects
                    .iter()
                    .position(|o| o.name == obj)
                    .ok_or_else(|| {
                        self.ctx
                            .err(w, format!("wrap object `{obj}` is not in the model"))
                    })?;
                let r = self
                    .ctx
                    .numbers(w, "range")?
                    .unwrap_or_else(|| vec![-1.0, -1.0]);
                if r.len() != 2 {
                    return Err(self.ctx.err(w, "range has two integers"));
                }
                wraps.push(PathWrap {
                    wrap_object,
                    method: self.ctx.text(w, "method").unwrap_or("hybrid").to_string(),
                    range: [r[0] as i32, r[1] as i32],
                });
            }
        }
        self.model.paths.push(GeometryPath {
            owner: name,
            points,
            wraps,
        });
        Ok(self.model.paths.len() - 1)
    }

    fn path_point(&mut self, p: Node<'a, 'i>, owner: &str) -> Result<PathPoint> {
        let tag = p.tag_name().name();
        let point_path = format!("{owner}/{}", name_of(p));
        let frame = self.socket_frame(p, &point_path, "socket_parent_frame")?;
        let location = self.ctx.vec3_or(p, "location", Vector3::zeros())?;
        let kind = match tag {
            "PathPoint" => {
                self.ctx.check_children(p, tag, &["socket_parent_frame", "location"]);
                PathPointKind::Fixed
            }
            "ConditionalPathPoint" => {
                self.ctx.check_children(p, tag, &["socket_parent_frame", "location", "range", "socket_coordinate", "coordinate"]);
                let tagc = if child(p, "socket_coordinate").is_some() { "socket_coordinate" } else { "coordinate" };
                PathPointKind::Conditional {
                    coordinate: self.coordinate_ref(p, tagc)?,
                    range: self.ctx.pair_or(p, "range", [0.0, 0.0])?,
                }
            }
            "MovingPathPoint" => {
                self.ctx.check_children(
                    p,
                    tag,
                    &["socket_parent_frame", "location", "x_location", "y_location", "z_location", "socket_x_coordinate", "socket_y_coordinate", "socket_z_coordinate"],
                );
                let mut components: [Option<(crate::function::Function, usize)>; 3] = [None, None, None];
                for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                    let Some(loc) = child(p, &format!("{axis}_location")) else { continue };
                    let Some(fnode) = elements(loc).next() else { continue };
                    let function = self.function(fnode)?;
                    let coordinate = self.coordinate_ref(p, &format!("socket_{axis}_coordinate"))?;
                    components[i] = Some((function, coordinate));
                }
                PathPointKind::Moving { components: Box::new(components) }
            }
            _ => return Err(self.ctx.err(p, "path point type not supported (PathPoint, ConditionalPathPoint and MovingPathPoint are)")),
        };
        Ok(PathPoint {
            name: name_of(p).into(),
            frame,
            location,
            kind,
        })
    }

    pub(super) fn contact_geometry(&mut self, set: Node<'a, 'i>) -> Result<()> {
        for g in objects(set) {
            let tag = g.tag_name().name();
            if tag != "Smith2018ContactMesh" {
                self.ctx
                    .note(tag.into(), g, "contact geometry type not read");
                continue;
            }
            self.ctx.check_children(
                g,
                tag,
                &[
                    "socket_frame",
                    "location",
                    "orientation",
                    "socket_scale_frame",
                    "mesh_file",
                    "elastic_modulus",
                    "poissons_ratio",
                    "thickness",
                    "use_variable_thickness",
                    "mesh_back_file",
                    "min_thickness",
                    "max_thickness",
                    "scale_factors",
                ],
            );
            let name = name_of(g).to_string();
            let frame =
                self.socket_frame(g, &format!("/contactgeometryset/{name}"), "socket_frame")?;
            let given = self
                .ctx
                .text(g, "mesh_file")
                .ok_or_else(|| self.ctx.err(g, "missing <mesh_file>"))?
                .to_string();
            let mesh_file = self.mesh(g, &given);
            let back = self
                .ctx
                .text(g, "mesh_back_file")
                .filter(|s| !s.is_empty())
                .map(str::to_string);
            let mesh_back_file = back.map(|b| self.mesh(g, &b));
            let mesh = ContactMesh {
                name,
                frame,
                in_frame: self.ctx.pose(g, "location", "orientation")?,
                mesh_file,
                mesh_back_file,
                elastic_modulus: self.ctx.f64_req(g, "elastic_modulus")?,
                poissons_ratio: self.ctx.f64_req(g, "poissons_ratio")?,
                thickness: self.ctx.f64_req(g, "thickness")?,
                use_variable_thickness: self.ctx.bool_or(g, "use_variable_thickness", false)?,
                thickness_range: [
                    self.ctx.f64_or(g, "min_thickness", 0.0)?,
                    self.ctx.f64_or(g, "max_thickness", f64::INFINITY)?,
                ],
                scale_factors: self
                    .ctx
                    .vec3_or(g, "scale_factors", Vector3::new(1.0, 1.0, 1.0))?,
            };
            self.model.contact_meshes.push(mesh);
        }
        Ok(())
    }

    fn articular_contact(&mut self, f: Node<'a, 'i>) -> Result<()> {
        self.ctx.check_children(
            f,
            "Smith2018ArticularContactForce",
            &[
                "appliesForce",
                "socket_target_mesh",
                "socket_casting_mesh",
                "min_proximity",
                "max_proximity",
                "elastic_foundation_formulation",
                "use_lumped_contact_model",
            ],
        );
        let mesh = |b: &Self, tag: &str| -> Result<usize> {
            let s = b
                .ctx
                .text(f, tag)
                .ok_or_else(|| b.ctx.err(f, format!("missing <{tag}>")))?;
            let name = s.rsplit('/').next().unwrap_or(s);
            b.model
                .contact_meshes
                .iter()
                .position(|m| m.name == name)
                .ok_or_else(|| {
                    b.ctx
                        .err(f, format!("{tag} `{s}` is not a contact mesh of the model"))
                })
        };
        let contact = ArticularContact {
            name: name_of(f).into(),
            target_mesh: mesh(self, "socket_target_mesh")?,
            casting_mesh: mesh(self, "socket_casting_mesh")?,
            proximity_range: [
                self.ctx.f64_or(f, "min_proximity", 0.0)?,
                self.ctx.f64_or(f, "max_proximity", 0.01)?,
            ],
            elastic_foundation_formulation: self
                .ctx
                .text(f, "elastic_foundation_formulation")
                .unwrap_or("linear")
                .to_string(),
            use_lumped_contact_model: self.ctx.bool_or(f, "use_lumped_contact_model", true)?,
            applies_force: self.ctx.bool_or(f, "appliesForce", true)?,
        };
        self.model.contacts.push(contact);
        Ok(())
    }
}
