//! Grood-Suntay joint coordinates of the femoral component relative to the tibial component.
//!
//! Frame: the CAMS-Knee tibial implant frame of a right knee, +x lateral, +y anterior,
//! +z superior. The pose maps femoral-component coordinates to tibial-component coordinates:
//! `x_tibia = R x_femur + p`.
//!
//! Rotations follow the clinical Grood-Suntay convention for the tibia relative to the femur
//! (flexion, adduction = varus and internal rotation positive), which for the femur relative to
//! the tibia gives
//!
//! ```text
//! R = Rz(-ie) * Ry(-aa) * Rx(fe)
//! ```
//!
//! This is exactly the inverse of the `knee_r` CustomJoint of the CAMS-Knee OpenSim model
//! (`R_femur_tibia = Rx(-flex) Ry(add) Rz(rot)`). The JCS axes are
//! `e1 = R x` (femur-fixed medio-lateral), `e3 = z` (tibia-fixed long axis) and the floating axis
//! `e2 = e3 x e1 / |e3 x e1| = Rz(-ie) y`. The translations are the components of the femoral
//! origin `p` along these (non-orthogonal) axes: `p = ml e1 + ap e2 + si e3`.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::error::GeometryError;

/// A rigid pose of the femoral component in the tibial-component frame (millimetres).
pub type Pose = Isometry3<f64>;

/// Where the femoral component is in the tibial frame, given either as a [`Pose`] or as
/// [`JointCoordinates`] (through [`JointCoordinates::to_pose`]): what arthro-contact's
/// `ContactModel::evaluate` accepts, so that the joint coordinates that
/// `ContactModel::evaluate_with_derivative` takes work there too.
///
/// ```
/// use arthro_geometry::{JointCoordinates, ToPose};
/// let q = JointCoordinates::from_degrees_mm(30.0, 0.0, 5.0, 0.0, -2.0, 37.0);
/// assert_eq!(ToPose::to_pose(&q), q.to_pose());
/// assert_eq!(q.to_pose().to_pose(), q.to_pose());
/// ```
pub trait ToPose {
    /// The pose of the femoral component in the tibial frame (mm).
    fn to_pose(&self) -> Pose;
}

impl ToPose for Pose {
    fn to_pose(&self) -> Pose {
        *self
    }
}

impl ToPose for JointCoordinates {
    fn to_pose(&self) -> Pose {
        JointCoordinates::to_pose(self)
    }
}

/// The six degrees of freedom of the tibiofemoral joint, in the canonical order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Dof {
    /// Flexion-extension, about the femur-fixed medio-lateral axis (flexion positive).
    Fe,
    /// Adduction-abduction (varus-valgus), about the floating axis (adduction = varus positive).
    Aa,
    /// Internal-external rotation, about the tibia-fixed long axis (tibial internal positive).
    Ie,
    /// Medio-lateral translation along the femur-fixed axis (lateral positive, right knee).
    Ml,
    /// Anterior-posterior translation along the floating axis (femur anterior positive).
    Ap,
    /// Superior-inferior translation along the tibia-fixed axis (femur superior positive).
    Si,
}

impl Dof {
    /// All six DOFs in the canonical order `FE, AA, IE, ML, AP, SI`.
    pub const ALL: [Dof; 6] = [Dof::Fe, Dof::Aa, Dof::Ie, Dof::Ml, Dof::Ap, Dof::Si];

    /// Position of this DOF in the canonical order (0..6).
    pub fn index(self) -> usize {
        self as usize
    }

    /// Upper-case short name as used in the papers (`FE`, `AA`, `IE`, `ML`, `AP`, `SI`).
    pub fn name(self) -> &'static str {
        match self {
            Dof::Fe => "FE",
            Dof::Aa => "AA",
            Dof::Ie => "IE",
            Dof::Ml => "ML",
            Dof::Ap => "AP",
            Dof::Si => "SI",
        }
    }

    /// Whether the DOF is a rotation (radians inside the code) or a translation (millimetres).
    pub fn is_rotation(self) -> bool {
        matches!(self, Dof::Fe | Dof::Aa | Dof::Ie)
    }
}

/// Grood-Suntay joint coordinates: radians for `fe`, `aa`, `ie`; millimetres for `ml`, `ap`, `si`.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct JointCoordinates {
    /// Flexion (+) / extension (-), radians.
    pub fe: f64,
    /// Adduction = varus (+) / abduction = valgus (-), radians.
    pub aa: f64,
    /// Tibial internal (+) / external (-) rotation, radians.
    pub ie: f64,
    /// Femoral origin along the femur-fixed medio-lateral axis `e1`, millimetres.
    pub ml: f64,
    /// Femoral origin along the floating axis `e2`, millimetres (anterior positive).
    pub ap: f64,
    /// Femoral origin along the tibia-fixed long axis `e3`, millimetres (superior positive).
    pub si: f64,
}

/// The derivative of the pose with respect to the six joint coordinates, as spatial twists.
///
/// Column `i` (in [`Dof::ALL`] order) holds `omega_i` (rad per unit of coordinate `i`) and `v_i`
/// (mm per unit of coordinate `i`), both in the tibial frame, such that a femur-fixed point with
/// tibial coordinates `X` moves as `dX/dq_i = omega_i x (X - p) + v_i`, where `p` is the femoral
/// origin. The unit of coordinate `i` is radians for rotations and millimetres for translations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointJacobian {
    /// Angular part, one column per DOF (rad / unit of the DOF).
    pub angular: [Vector3<f64>; 6],
    /// Linear part: velocity of the femoral origin, one column per DOF (mm / unit of the DOF).
    pub linear: [Vector3<f64>; 6],
    /// The femoral origin `p` in the tibial frame (mm) at which the Jacobian was evaluated.
    pub origin: Vector3<f64>,
}

impl JointJacobian {
    /// Velocity of the femur-fixed point at tibial coordinates `x` per unit of coordinate `dof`.
    pub fn point_velocity(&self, dof: Dof, x: &Vector3<f64>) -> Vector3<f64> {
        let i = dof.index();
        self.angular[i].cross(&(x - self.origin)) + self.linear[i]
    }
}

/// Human-readable form for messages: `fe`, `aa`, `ie` in degrees and `ml`, `ap`, `si` in mm, with
/// the formatter's precision (4 decimals unless given, e.g. `{:.2}`).
impl std::fmt::Display for JointCoordinates {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = f.precision().unwrap_or(4);
        write!(
            f,
            "fe {:.p$} deg, aa {:.p$} deg, ie {:.p$} deg, ml {:.p$} mm, ap {:.p$} mm, si {:.p$} mm",
            self.fe.to_degrees(),
            self.aa.to_degrees(),
            self.ie.to_degrees(),
            self.ml,
            self.ap,
            self.si
        )
    }
}

impl JointCoordinates {
    /// Coordinates from an array in [`Dof::ALL`] order (radians, millimetres).
    pub fn from_array(q: [f64; 6]) -> Self {
        Self {
            fe: q[0],
            aa: q[1],
            ie: q[2],
            ml: q[3],
            ap: q[4],
            si: q[5],
        }
    }

    /// The coordinates as an array in [`Dof::ALL`] order (radians, millimetres).
    pub fn to_array(&self) -> [f64; 6] {
        [self.fe, self.aa, self.ie, self.ml, self.ap, self.si]
    }

    /// Coordinates given in degrees (rotations) and millimetres (translations).
    pub fn from_degrees_mm(fe: f64, aa: f64, ie: f64, ml: f64, ap: f64, si: f64) -> Self {
        Self {
            fe: fe.to_radians(),
            aa: aa.to_radians(),
            ie: ie.to_radians(),
            ml,
            ap,
            si,
        }
    }

    /// The coordinates in [`Dof::ALL`] order in degrees (rotations) and millimetres
    /// (translations), the units of files and papers; the inverse of [`Self::from_degrees_mm`].
    pub fn to_degrees_mm(&self) -> [f64; 6] {
        [
            self.fe.to_degrees(),
            self.aa.to_degrees(),
            self.ie.to_degrees(),
            self.ml,
            self.ap,
            self.si,
        ]
    }

    /// The value of one DOF (radians or millimetres).
    pub fn get(&self, dof: Dof) -> f64 {
        self.to_array()[dof.index()]
    }

    /// Sets the value of one DOF (radians or millimetres).
    pub fn set(&mut self, dof: Dof, value: f64) {
        let mut q = self.to_array();
        q[dof.index()] = value;
        *self = Self::from_array(q);
    }

    /// The rotation of the femoral component in the tibial frame, `Rz(-ie) Ry(-aa) Rx(fe)`.
    pub fn rotation(&self) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), -self.ie)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), -self.aa)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), self.fe)
    }

    /// The JCS axes `[e1, e2, e3]` in the tibial frame (unit vectors; e1 and e3 are not
    /// orthogonal unless `aa = 0`).
    pub fn axes(&self) -> [Vector3<f64>; 3] {
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), -self.ie);
        let e1 = self.rotation() * Vector3::x();
        let e2 = rz * Vector3::y();
        [e1, e2, Vector3::z()]
    }

    /// The femoral origin in the tibial frame (mm): `ml e1 + ap e2 + si e3`.
    pub fn origin(&self) -> Vector3<f64> {
        let [e1, e2, e3] = self.axes();
        e1 * self.ml + e2 * self.ap + e3 * self.si
    }

    /// The pose of the femoral component in the tibial frame.
    pub fn to_pose(&self) -> Pose {
        Isometry3::from_parts(
            Translation3::from(self.origin()),
            UnitQuaternion::from_rotation_matrix(&self.rotation()),
        )
    }

    /// The joint coordinates of a pose, exactly (no iteration).
    ///
    /// Fails with [`GeometryError::GimbalLock`] when the femoral medio-lateral axis is parallel to
    /// the tibial long axis (|aa| = 90 deg), where the JCS is undefined.
    pub fn from_pose(pose: &Pose) -> Result<Self, GeometryError> {
        let r: Matrix3<f64> = pose.rotation.to_rotation_matrix().into_inner();
        // R = Rz(g) Ry(b) Rx(a) with a = fe, b = -aa, g = -ie.
        let cb = (r[(2, 1)].powi(2) + r[(2, 2)].powi(2)).sqrt();
        if cb < 1e-12 {
            return Err(GeometryError::GimbalLock);
        }
        let b = (-r[(2, 0)]).atan2(cb);
        let a = r[(2, 1)].atan2(r[(2, 2)]);
        let g = r[(1, 0)].atan2(r[(0, 0)]);
        let mut q = Self {
            fe: a,
            aa: -b,
            ie: -g,
            ..Self::default()
        };
        let [e1, e2, e3] = q.axes();
        let basis = Matrix3::from_columns(&[e1, e2, e3]);
        let t = basis
            .lu()
            .solve(&pose.translation.vector)
            .ok_or(GeometryError::GimbalLock)?;
        q.ml = t[0];
        q.ap = t[1];
        q.si = t[2];
        Ok(q)
    }

    /// The analytic derivative of the pose with respect to the six coordinates.
    ///
    /// With `R = A B C`, `A = Rz(-ie)`, `B = Ry(-aa)`, `C = Rx(fe)`:
    /// `dR/dfe = [e1]x R`, `dR/daa = -[e2]x R`, `dR/die = -[z]x R`, and
    /// `p = ml e1 + ap e2 + si e3` with `de1/daa = -e2 x e1`, `de1/die = -z x e1`,
    /// `de2/die = -z x e2`.
    pub fn jacobian(&self) -> JointJacobian {
        let [e1, e2, e3] = self.axes();
        let z = Vector3::z();
        let zero = Vector3::zeros();
        let angular = [e1, -e2, -z, zero, zero, zero];
        let linear = [
            zero,
            -(e2.cross(&e1)) * self.ml,
            -(z.cross(&e1)) * self.ml - (z.cross(&e2)) * self.ap,
            e1,
            e2,
            e3,
        ];
        JointJacobian {
            angular,
            linear,
            origin: self.origin(),
        }
    }
}

#[cfg(test)]
#[path = "joint_tests.rs"]
mod tests;
