//! Joints, their coordinates and the functions of a `CustomJoint`'s spatial transform.

use std::collections::VecDeque;

use nalgebra::Vector3;
use roxmltree::Node;

use super::Builder;
use super::xml::{child, elements, name_of, objects};
use crate::error::Result;
use crate::function::Function;
use crate::model::{Coordinate, Joint, JointKind, MotionType, TransformAxis};

const AXIS_NAMES: [&str; 6] = [
    "rotation1",
    "rotation2",
    "rotation3",
    "translation1",
    "translation2",
    "translation3",
];

impl<'c, 'a, 'i> Builder<'c, 'a, 'i> {
    pub(super) fn joints(&mut self, set: Node<'a, 'i>) -> Result<()> {
        let mut joints = Vec::new();
        for j in objects(set) {
            joints.push(self.joint(j)?);
        }
        // Order: a joint after the joint that poses its parent body (breadth-first from ground).
        let n_bodies = self.model.bodies.len();
        let mut child_of: Vec<Option<usize>> = vec![None; n_bodies];
        for (k, (joint, node)) in joints.iter().enumerate() {
            let child = self.model.frames[joint.child_frame].body;
            if child == 0 {
                return Err(self.ctx.err(*node, "the ground cannot be a joint's child"));
            }
            if child_of[child].is_some() {
                return Err(self.ctx.err(
                    *node,
                    "a second joint for the same child body (closed loops are not read)",
                ));
            }
            child_of[child] = Some(k);
        }
        let mut order = Vec::with_capacity(joints.len());
        let mut queue = VecDeque::from([0usize]);
        while let Some(body) = queue.pop_front() {
            for (k, (joint, _)) in joints.iter().enumerate() {
                if self.model.frames[joint.parent_frame].body == body {
                    order.push(k);
                    queue.push_back(self.model.frames[joint.child_frame].body);
                }
            }
        }
        if order.len() != joints.len() {
            let (_, node) = joints
                .iter()
                .enumerate()
                .find(|(k, _)| !order.contains(k))
                .map(|(_, j)| j)
                .ok_or_else(|| crate::error::MusculoError::InvalidInput("joint order".into()))?;
            return Err(self.ctx.err(
                *node,
                "the parent body is not connected to the ground through parent-to-child joints",
            ));
        }
        if let Some(body) = (1..n_bodies).find(|&b| child_of[b].is_none()) {
            let name = self.model.bodies[body].name.clone();
            return Err(crate::error::MusculoError::InvalidInput(format!(
                "{}: body `{name}` has no joint",
                self.ctx.path.display()
            )));
        }
        // Coordinates in OpenSim's order: joints in file order, each joint's in its order.
        let mut file_coords: Vec<Vec<(Coordinate, Vec<String>)>> = Vec::new();
        for (joint, node) in &joints {
            let mut cs = Vec::new();
            if let Some(list) = child(*node, "coordinates") {
                for c in elements(list) {
                    cs.push((self.coordinate(c, &joint.name)?, Vec::new()));
                }
            }
            file_coords.push(cs);
        }
        let mut index_of_new = vec![0usize; joints.len()];
        for (pos, &k) in order.iter().enumerate() {
            index_of_new[k] = pos;
        }
        for (k, cs) in file_coords.into_iter().enumerate() {
            let joint_pos = index_of_new[k];
            for (mut c, _) in cs {
                c.joint = joint_pos;
                if self.model.coordinate_index(&c.name).is_some() {
                    return Err(self.ctx.err(
                        joints[k].1,
                        format!("coordinate `{}` defined twice", c.name),
                    ));
                }
                self.model.coordinates.push(c);
                let ci = self.model.coordinates.len() - 1;
                joints[k].0.coordinates.push(ci);
            }
        }
        // Now the transform axes can refer to coordinates by index.
        let mut ordered: Vec<Option<(Joint, Node)>> = joints.into_iter().map(Some).collect();
        for &k in &order {
            let (mut joint, node) = ordered[k]
                .take()
                .ok_or_else(|| crate::error::MusculoError::InvalidInput("joint order".into()))?;
            joint.kind = self.joint_kind(node, &joint)?;
            let child = self.model.frames[joint.child_frame].body;
            self.model.body_joint[child] = Some(self.model.joints.len());
            self.model.joints.push(joint);
        }
        self.motion_types();
        Ok(())
    }

    fn joint(&mut self, j: Node<'a, 'i>) -> Result<(Joint, Node<'a, 'i>)> {
        let kind = j.tag_name().name();
        if !matches!(kind, "CustomJoint" | "WeldJoint" | "PinJoint") {
            return Err(self.ctx.err(
                j,
                "joint type not supported (CustomJoint, WeldJoint and PinJoint are)",
            ));
        }
        self.ctx.check_children(
            j,
            kind,
            &[
                "socket_parent_frame",
                "socket_child_frame",
                "coordinates",
                "frames",
                "SpatialTransform",
                "reverse",
            ],
        );
        if self.ctx.bool_or(j, "reverse", false)? {
            return Err(self.ctx.err(j, "reversed joints are not supported"));
        }
        let owner = format!("/jointset/{}", name_of(j));
        let parent_frame = self.socket_frame(j, &owner, "socket_parent_frame")?;
        let child_frame = self.socket_frame(j, &owner, "socket_child_frame")?;
        Ok((
            Joint {
                name: name_of(j).to_string(),
                kind: JointKind::Weld,
                parent_frame,
                child_frame,
                coordinates: Vec::new(),
            },
            j,
        ))
    }

    fn coordinate(&mut self, c: Node<'a, 'i>, joint: &str) -> Result<Coordinate> {
        if c.tag_name().name() != "Coordinate" {
            return Err(self.ctx.err(c, "expected <Coordinate>"));
        }
        self.ctx.check_children(
            c,
            "Coordinate",
            &[
                "default_value",
                "default_speed_value",
                "range",
                "clamped",
                "locked",
                "prescribed",
                "prescribed_function",
                "is_free_to_satisfy_constraints",
                "motion_type",
            ],
        );
        let range = self
            .ctx
            .pair_or(c, "range", [-std::f64::consts::PI, std::f64::consts::PI])?;
        Ok(Coordinate {
            name: name_of(c).to_string(),
            path: format!("/jointset/{joint}/{}", name_of(c)),
            joint: 0,
            default_value: self.ctx.f64_or(c, "default_value", 0.0)?,
            range,
            clamped: self.ctx.bool_or(c, "clamped", true)?,
            locked: self.ctx.bool_or(c, "locked", false)?,
            prescribed: self.ctx.bool_or(c, "prescribed", false)?,
            motion_type: MotionType::Rotational,
        })
    }

    fn joint_kind(&mut self, j: Node<'a, 'i>, joint: &Joint) -> Result<JointKind> {
        match j.tag_name().name() {
            "WeldJoint" => {
                if !joint.coordinates.is_empty() {
                    return Err(self.ctx.err(j, "a WeldJoint has no coordinates"));
                }
                Ok(JointKind::Weld)
            }
            "PinJoint" => {
                if joint.coordinates.len() != 1 {
                    return Err(self.ctx.err(j, "a PinJoint has exactly one coordinate"));
                }
                Ok(JointKind::Pin)
            }
            _ => {
                let st = child(j, "SpatialTransform")
                    .ok_or_else(|| self.ctx.err(j, "missing <SpatialTransform>"))?;
                let mut axes = Vec::with_capacity(6);
                for (i, name) in AXIS_NAMES.iter().enumerate() {
                    let ta = elements(st)
                        .find(|a| a.tag_name().name() == "TransformAxis" && name_of(*a) == *name)
                        .ok_or_else(|| {
                            self.ctx
                                .err(st, format!("missing <TransformAxis name=\"{name}\">"))
                        })?;
                    axes.push(self.transform_axis(ta, joint, i)?);
                }
                let axes: [TransformAxis; 6] = axes
                    .try_into()
                    .map_err(|_| self.ctx.err(st, "six transform axes expected"))?;
                Ok(JointKind::Custom(Box::new(axes)))
            }
        }
    }

    fn transform_axis(
        &mut self,
        ta: Node<'a, 'i>,
        joint: &Joint,
        index: usize,
    ) -> Result<TransformAxis> {
        self.ctx.check_children(
            ta,
            "TransformAxis",
            &[
                "coordinates",
                "axis",
                "function",
                "Constant",
                "LinearFunction",
                "SimmSpline",
                "MultiplierFunction",
                "PolynomialFunction",
                "NaturalCubicSpline",
                "GCVSpline",
                "PiecewiseLinearFunction",
                "PiecewiseConstantFunction",
                "StepFunction",
                "Sine",
                "FunctionAdapter",
            ],
        );
        let names: Vec<&str> = self
            .ctx
            .text(ta, "coordinates")
            .unwrap_or("")
            .split_whitespace()
            .collect();
        if names.len() > 1 {
            return Err(self.ctx.err(
                ta,
                "an axis driven by more than one coordinate is not supported",
            ));
        }
        let coordinate = match names.first() {
            None => None,
            Some(n) => Some(
                joint
                    .coordinates
                    .iter()
                    .copied()
                    .find(|&c| self.model.coordinates[c].name == *n)
                    .ok_or_else(|| {
                        self.ctx
                            .err(ta, format!("coordinate `{n}` is not one of the joint's"))
                    })?,
            ),
        };
        let axis = self.ctx.vec3_or(ta, "axis", Vector3::zeros())?;
        let norm = axis.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(self.ctx.err(ta, "the axis must be a non-zero vector"));
        }
        let fnode = elements(ta)
            .find(|e| !matches!(e.tag_name().name(), "coordinates" | "axis"))
            .map(|e| {
                if e.tag_name().name() == "function" {
                    elements(e).next().unwrap_or(e)
                } else {
                    e
                }
            });
        let function = match fnode {
            Some(f) => self.function(f)?,
            // OpenSim's default: a constant 0 without coordinate, identity with one.
            None if coordinate.is_some() => Function::identity(),
            None => Function::Constant(0.0),
        };
        let _ = index;
        Ok(TransformAxis {
            coordinate,
            axis: axis / norm,
            function,
        })
    }

    /// A function element (see [`super::xml::read_function`]).
    pub(super) fn function(&mut self, f: Node<'a, 'i>) -> Result<Function> {
        super::xml::read_function(self.ctx, f)
    }

    /// OpenSim 4.6's classification, checked on lenhart2015: the first axis of a
    /// `CustomJoint` that uses the coordinate decides; a `LinearFunction` there makes it
    /// rotational or translational by the axis, any other function makes it coupled.
    fn motion_types(&mut self) {
        for ci in 0..self.model.coordinates.len() {
            let joint = &self.model.joints[self.model.coordinates[ci].joint];
            let mt = match &joint.kind {
                JointKind::Custom(axes) => axes
                    .iter()
                    .enumerate()
                    .find(|(_, a)| a.coordinate == Some(ci))
                    .map(|(i, a)| match (&a.function, i < 3) {
                        (Function::Linear { .. }, true) => MotionType::Rotational,
                        (Function::Linear { .. }, false) => MotionType::Translational,
                        _ => MotionType::Coupled,
                    })
                    .unwrap_or(MotionType::Rotational),
                _ => MotionType::Rotational,
            };
            self.model.coordinates[ci].motion_type = mt;
        }
    }
}
