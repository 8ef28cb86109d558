//! The truth model: the implant as it is in the subject, which differs from its CAD model.
//!
//! - **Insert surface deviation** (creep and wear in the loaded dish): every insert vertex moves
//!   along its (area-weighted) vertex normal, into the polyethylene, by
//!   `delta(x, y) = D_k (1 - r^2)^2` for `r^2 = ((x - x_k) / a)^2 + ((y - y_0) / b)^2 < 1`
//!   (zero outside), per compartment `k` with dish centre `x_k`; the layer under each triangle
//!   becomes thinner by the same amount (its thickness is recomputed from the moved centroid to
//!   the flat backside). `(1 - r^2)^2` is our choice of a smooth (C^1) patch. Depths `D_k` are
//!   drawn per subject: medial 0.15-0.30 mm, lateral 0.10-0.20 mm; patch semi-axes
//!   `a = 8 mm` (ML), `b = 12 mm` (AP), centred `y_0 = -2 mm` (just behind the dish lowest
//!   point, where the stance-phase contact of an ultra-congruent design sits). Sizes are our
//!   choice, of the order issue 6 asks (0.1-0.3 mm) and of retrievals: Hernigou et al. 2008
//!   (Open Orthop J 2:51, 55 retrieved medial unicompartmental tibial components) measured a
//!   mean linear penetration of 0.25 mm per year (creep 0.12, true wear 0.13 mm per year), creep
//!   highest in the first years.
//! - **Misregistration** between the frame in which the loads are measured (the instrumented
//!   tray's) and the frame in which the kinematics are reported (the implant's CAD frame, in
//!   which the fluoroscopic registration and this model's geometry live): the load frame is
//!   rotated by 0.5 deg about a random axis and shifted by 0.5 mm along a random direction,
//!   drawn per subject. The sizes are our choice (issue 6's example); they are of the order of
//!   the component placement and calibration tolerances one would expect, not a measured value.
//!
//! - **Contact mechanics** differ from the analysis model's as the LDCS paper's FE model differs
//!   from an elastic foundation: regularised Coulomb friction, mu = [`TRUTH_FRICTION`] (0.04, the
//!   paper's FE value; the in vivo value is not known); the Fregly et al. 2008 law with its
//!   pressure scaled by [`FOUNDATION_PRESSURE_SCALE`] and a support that sinks by
//!   [`SUPPORT_COMPLIANCE_MM_PER_N`] times the axial force, fitted (our choice of form) to the
//!   CalculiX FE / EF ratios of papers.md on the ultra-congruent dish (indentation 1.67-1.82
//!   times, peak pressure 0.72-0.78 times; [`foundation_at_load`]).
//!
//! The true kinematics are the equilibrium of the contact on this truth implant under the trial's
//! loads, in load control with flexion prescribed ([`arthro_scenarios::Scenario::lc`]: AA, IE,
//! AP, SI under the loads, ML free), solved by the arthro-scenarios trial driver (its start
//! strategy and friction state), then lowered by the support's sink. The
//! true loads written to the trial are the truth implant's contact wrench at that equilibrium,
//! expressed in the load frame: they equal the template's loads in the four load-controlled
//! generalized forces, and differ in the ML force (ML is free, so the contact's ML generalized
//! force vanishes) and the FE moment (flexion is prescribed; the contact's FE moment is what the
//! geometry gives).

use arthro_contact::{
    ContactModel, ContactOptions, FemoralSurface, FreglyLaw, Friction, InsertLayer, Thickness,
};
use arthro_data::CanonicalChannel;
use arthro_geometry::implant::{Implant, ImplantPreset};
use arthro_geometry::{Compartment, Dof, JointCoordinates, TriMesh};
use arthro_scenarios::{
    ContactJointModel, Control, DriverOptions, FrameReport, FrameStatus, FrameTargets, JointModel,
    Scenario, ScenarioPreset, Series, SolverOptions, Wrench, simulate_trial,
    solve_frame_with_restarts, trial_from_targets,
};
use nalgebra::{Point3, Rotation3, Unit, Vector3};

use crate::Error;

/// Pressure scale of the truth's Fregly law (the analysis model's law times this; our choice,
/// fitted by `examples/foundation_ratios.rs` so that on the unworn ultra-congruent dish at 1000
/// and 2000 N the truth's peak pressure is the CalculiX FE's fraction of the elastic
/// foundation's, 0.72 / 0.78, papers.md "CalculiX").
pub const FOUNDATION_PRESSURE_SCALE: f64 = 0.67;

/// Compliance of the truth insert's support (mm/N): the insert sinks along the tibial axis by
/// this times the compressive axial force, in series with the foundation (the bulk deflection
/// of the FE inlay that an elastic foundation lacks). Our choice, fitted with
/// [`FOUNDATION_PRESSURE_SCALE`] so that the truth's indentation is the CalculiX FE's multiple of
/// the elastic foundation's, 1.67 / 1.82 at 1000 / 2000 N.
pub const SUPPORT_COMPLIANCE_MM_PER_N: f64 = 3.5e-6;

/// Indentation (mm, from first touch) and peak pressure (MPa) of the unworn ultra-congruent
/// preset at the truth's element sizes under `load_n` (N) straight down at the nominal pose,
/// with the Fregly law scaled by `pressure_scale` and a support of `compliance_mm_per_n`:
/// the comparison of papers.md's CalculiX results (FE against EF), for the truth foundation
/// against the analysis model's (`pressure_scale = 1`, `compliance = 0`).
///
/// # Errors
/// [`Error::Model`] if the implant cannot be built or the frame does not converge.
pub fn foundation_at_load(
    pressure_scale: f64,
    compliance_mm_per_n: f64,
    load_n: f64,
) -> Result<(f64, f64), Error> {
    let mut params = ImplantPreset::UltraCongruent
        .params()
        .with_element_size(1.2);
    params.femur.element_size_mm = 0.8;
    let implant = Implant::build(params).map_err(|e| Error::model("implant", &e))?;
    let contact = ContactModel::from_implant(&implant, scaled_fregly(pressure_scale)?)
        .map_err(|e| Error::model("contact", &e))?;
    let nominal = implant.nominal_coordinates();
    let mut model = ContactJointModel::new(&contact);
    let options = TruthParams::default_solver();
    let mut solve = |load: f64| {
        let w = Wrench::new(Vector3::new(0.0, 0.0, -load), Vector3::zeros());
        let mut scenario = Scenario::lc(&FrameTargets {
            loads: w,
            coordinates: nominal,
        });
        for dof in Dof::ALL {
            if dof != Dof::Si {
                scenario.set(dof, Control::Displacement(nominal.get(dof)));
            }
        }
        let mut start = nominal;
        start.si += 0.2;
        let sol = solve_frame_with_restarts(&mut model, &scenario, (start, &[]), &options)
            .and_then(|s| s.require_converged(&options))
            .map_err(|e| Error::model("foundation", &e))?;
        let r = model
            .contact_at(&sol.coordinates)
            .map_err(|e| Error::model("foundation", &e))?;
        Ok::<_, Error>((
            sol.coordinates.si - compliance_mm_per_n * load,
            r.total.peak_pressure,
        ))
    };
    // "First touch" is read at 1 N (the faceted surfaces touch before the nominal pose).
    let (touch, _) = solve(1.0)?;
    let (si, peak) = solve(load_n)?;
    let indentation = touch - si;
    Ok((indentation, peak))
}

/// The Fregly et al. 2008 law with its pressure scaled by `scale`: `FreglyLaw(eps0, scale p0,
/// n, nu)` gives `scale` times the default law's pressure at every depth (its depth-pressure
/// relation `d = c h (p + n p^n / p0^(n-1))` with `c` proportional to `1 / p0`).
fn scaled_fregly(scale: f64) -> Result<FreglyLaw, Error> {
    let (eps0, p0, n, nu) = FreglyLaw::default().parameters();
    FreglyLaw::new(eps0, scale * p0, n, nu).map_err(|e| Error::model("truth law", &e))
}

/// One compartment's creep-and-wear patch (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WearPatch {
    /// The compartment (right-knee frame).
    pub compartment: Compartment,
    /// Peak depth `D_k` at the patch centre, mm (into the insert).
    pub depth_mm: f64,
    /// AP position `y_0` of the patch centre, mm.
    pub centre_y_mm: f64,
    /// Medio-lateral semi-axis `a`, mm.
    pub semi_axis_ml_mm: f64,
    /// Antero-posterior semi-axis `b`, mm.
    pub semi_axis_ap_mm: f64,
}

impl WearPatch {
    /// The depth (mm, >= 0) at `(x, y)` for a dish centred at `x_k` (mm).
    pub fn depth_at(&self, x_k: f64, x: f64, y: f64) -> f64 {
        let r2 = ((x - x_k) / self.semi_axis_ml_mm).powi(2)
            + ((y - self.centre_y_mm) / self.semi_axis_ap_mm).powi(2);
        if r2 < 1.0 {
            self.depth_mm * (1.0 - r2).powi(2)
        } else {
            0.0
        }
    }
}

/// The rigid transform from the kinematics (implant) frame to the load frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Misregistration {
    /// Rotation of the load frame relative to the implant frame.
    pub rotation: Rotation3<f64>,
    /// Origin of the load frame in the implant frame, mm.
    pub origin_mm: Vector3<f64>,
}

impl Misregistration {
    /// No misregistration.
    pub fn identity() -> Self {
        Self {
            rotation: Rotation3::identity(),
            origin_mm: Vector3::zeros(),
        }
    }

    /// A rotation by `angle_deg` about `axis` and a shift of `shift_mm` along `direction`.
    pub fn new(axis: Vector3<f64>, angle_deg: f64, direction: Vector3<f64>, shift_mm: f64) -> Self {
        let rotation =
            Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle_deg.to_radians());
        Self {
            rotation,
            origin_mm: direction.normalize() * shift_mm,
        }
    }

    /// A wrench at the implant origin in the implant frame (N, N*mm), expressed at the load
    /// frame's origin in the load frame: `F_L = R^T F`, `M_L = R^T (M - o x F)`
    /// ([`Wrench::in_frame`]).
    pub fn to_load_frame(&self, w: &Wrench) -> Wrench {
        w.in_frame(&self.rotation, &self.origin_mm)
    }

    /// The inverse of [`Misregistration::to_load_frame`]: `F = R F_L`, `M = R M_L + o x F`.
    pub fn to_implant_frame(&self, w: &Wrench) -> Wrench {
        w.from_frame(&self.rotation, &self.origin_mm)
    }
}

/// Parameters of a truth implant.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthParams {
    /// Femoral element size, mm (the preset's 0.5 mm by default).
    pub femur_element_mm: f64,
    /// Insert element size, mm (the preset's 0.9 mm by default).
    pub insert_element_mm: f64,
    /// Medial and lateral creep-and-wear patches.
    pub wear: [WearPatch; 2],
    /// The load frame relative to the implant frame.
    pub misregistration: Misregistration,
    /// Solver settings ([`TruthParams::default_solver`]).
    pub solver: SolverOptions,
    /// Acceptance of a frame on which Newton stalls above the solver tolerances
    /// ([`Acceptance`]). Such a frame is kept and counted ([`TruthSolution::relaxed_frames`]).
    pub acceptance: Acceptance,
    /// Coulomb friction coefficient of the truth's contact (regularised, arthro-contact's
    /// `Friction` with its default elastic slip): [`TRUTH_FRICTION`].
    pub friction: f64,
    /// Pressure scale of the truth's Fregly law: [`FOUNDATION_PRESSURE_SCALE`].
    pub pressure_scale: f64,
    /// Support compliance, mm/N: [`SUPPORT_COMPLIANCE_MM_PER_N`].
    pub support_compliance_mm_per_n: f64,
}

/// The truth's friction coefficient: 0.04, the LDCS paper's FE model (papers.md A). The in vivo
/// coefficient of the subjects' implants is not known.
pub const TRUTH_FRICTION: f64 = 0.04;

/// Residual bounds for keeping a stalled frame: a force residual up to
/// `max(min_force_n, force_fraction |F|)` and a moment residual up to
/// `max(min_moment_nmm, lever_mm |F|)` per radian, `|F|` the frame's applied force.
///
/// Why a stalled frame may be kept: the true loads written are the contact wrench at the true
/// kinematics, so loads and kinematics are exactly consistent whatever the residual; the
/// residual only says how far the true loads are from the template's (here below 2 % of the
/// force and a 0.5 mm shift of its line of action, of the order of the measured trials' load
/// errors of 1.4 % of each range) and, in ML, how far the contact's ML generalized force is
/// from zero (a small ML load carried by the subject's soft tissues, in the truth's terms).
/// Stalls (residuals of a few N that no accepted Newton step reduces) occur on the meshed
/// conforming contact at high loads and on the posterior femoral arc, with or without the
/// insert deviation, at every element size tried (0.9/0.5 mm and 1.2/0.8 mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Acceptance {
    /// Force residual floor, N.
    pub min_force_n: f64,
    /// Force residual as a fraction of the applied force.
    pub force_fraction: f64,
    /// Moment residual floor, N*mm per radian.
    pub min_moment_nmm: f64,
    /// Moment residual as a lever arm times the applied force, mm.
    pub lever_mm: f64,
}

impl Default for Acceptance {
    /// 5 N or 2 % of the force; 200 N*mm or 0.5 mm times the force (our choices, see above).
    fn default() -> Self {
        Self {
            min_force_n: 5.0,
            force_fraction: 0.02,
            min_moment_nmm: 200.0,
            lever_mm: 0.5,
        }
    }
}

impl TruthParams {
    /// The ultra-congruent preset's element sizes, the given wear depths (medial, lateral; mm)
    /// on the patch geometry of the module docs, and `misregistration`.
    pub fn new(
        medial_depth_mm: f64,
        lateral_depth_mm: f64,
        misregistration: Misregistration,
    ) -> Self {
        let params = ImplantPreset::UltraCongruent.params();
        let patch = |compartment, depth_mm| WearPatch {
            compartment,
            depth_mm,
            centre_y_mm: -2.0,
            semi_axis_ml_mm: 8.0,
            semi_axis_ap_mm: 12.0,
        };
        Self {
            femur_element_mm: params.femur.element_size_mm,
            insert_element_mm: params.insert.element_size_mm,
            wear: [
                patch(Compartment::Medial, medial_depth_mm),
                patch(Compartment::Lateral, lateral_depth_mm),
            ],
            misregistration,
            solver: Self::default_solver(),
            acceptance: Acceptance::default(),
            friction: TRUTH_FRICTION,
            pressure_scale: FOUNDATION_PRESSURE_SCALE,
            support_compliance_mm_per_n: SUPPORT_COMPLIANCE_MM_PER_N,
        }
    }

    /// The truth model's solver settings: residual tolerances 1e-2 N and 1 N*mm per radian
    /// (1e-3 N*m per radian), 200 iterations, the arthro-scenarios default step bounds. The
    /// tolerances are three orders of magnitude below the load errors of the measured trials
    /// (1-2 % of ranges of hundreds of N and several N*m), so the truth is exact at the scale
    /// of every error studied; tighter tolerances stall on the faceted energy of a meshed
    /// conforming contact without changing the result at that scale.
    pub fn default_solver() -> SolverOptions {
        SolverOptions {
            max_iterations: 200,
            force_tolerance: 1e-2,
            moment_tolerance: 1.0,
            ..SolverOptions::default()
        }
    }
}

/// The truth implant: the ultra-congruent preset with a deviated insert, the Fregly et al. 2008
/// pressure law ([`FreglyLaw::default`]) and the load-frame misregistration.
#[derive(Debug)]
pub struct TruthModel {
    joint: JointModel<FreglyLaw>,
    nominal: JointCoordinates,
    params: TruthParams,
    max_deviation_mm: f64,
}

/// A solved trial of the truth model: per frame the joint coordinates (implant frame) and the
/// contact wrench (load frame).
#[derive(Debug, Clone, PartialEq)]
pub struct TruthSolution {
    /// Joint coordinates per frame (radians, mm), implant frame.
    pub coordinates: Vec<JointCoordinates>,
    /// The contact wrench per frame, at the load frame's origin in the load frame (N, N*mm).
    pub loads: Vec<Wrench>,
    /// Newton iterations per frame.
    pub iterations: Vec<usize>,
    /// Frames kept at the acceptance tolerances ([`TruthParams::acceptance`]).
    pub relaxed_frames: usize,
}

impl TruthModel {
    /// Builds the truth implant.
    ///
    /// # Errors
    /// [`Error::Model`] if the implant cannot be meshed or the contact model built.
    pub fn new(params: TruthParams) -> Result<Self, Error> {
        let implant_params = ImplantPreset::UltraCongruent
            .params()
            .with_element_size(params.insert_element_mm);
        let mut implant_params = implant_params;
        implant_params.femur.element_size_mm = params.femur_element_mm;
        let spacing = implant_params.condyle_spacing_mm;
        let t0 = implant_params.insert.thickness_mm;
        let implant = Implant::build(implant_params).map_err(|e| Error::model("implant", &e))?;
        let (insert, max_deviation_mm) = deviate_insert(implant.insert(), &params.wear, spacing)?;
        let thickness: Vec<f64> = (0..insert.len())
            .map(|t| insert.centroid(t).z + t0)
            .collect();
        let layer = InsertLayer::new(&insert, Thickness::PerElement(thickness))
            .and_then(|l| l.with_compartments(implant.insert_compartments()))
            .map_err(|e| Error::model("insert layer", &e))?;
        let surface = FemoralSurface::new(implant.femur())
            .map_err(|e| Error::model("femoral surface", &e))?;
        // Serial contact passes: the generator runs trials in parallel instead, which keeps the
        // cores busier than a parallel pass over a few thousand elements (results identical).
        let friction =
            Friction::coulomb(params.friction).map_err(|e| Error::model("truth friction", &e))?;
        let contact = ContactModel::new(layer, surface, scaled_fregly(params.pressure_scale)?)
            .with_options(ContactOptions {
                parallel: false,
                ..ContactOptions::default()
            })
            .map_err(|e| Error::model("contact options", &e))?
            .with_friction(friction);
        Ok(Self {
            joint: JointModel::new(contact),
            nominal: implant.nominal_coordinates(),
            params,
            max_deviation_mm,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &TruthParams {
        &self.params
    }

    /// The largest vertex displacement of the insert surface, mm.
    pub fn max_deviation_mm(&self) -> f64 {
        self.max_deviation_mm
    }

    /// The contact model (deviated insert, femur, scaled law, friction).
    pub fn contact(&self) -> &ContactModel<FreglyLaw> {
        self.joint.contact()
    }

    /// The implant's nominal coordinates (femur touching the undeviated dish lowest points).
    pub fn nominal_coordinates(&self) -> JointCoordinates {
        self.nominal
    }

    /// Whether a stalled frame is in contact and within the acceptance tolerances (its
    /// largest residual relative to the solver tolerance, within the bound of its kind).
    fn acceptable(&self, frame: &FrameReport, loads: &Wrench) -> bool {
        let a = self.params.acceptance;
        let f = loads.force.norm();
        let bound = if frame.worst_dof.is_rotation() {
            a.min_moment_nmm.max(a.lever_mm * f)
        } else {
            a.min_force_n.max(a.force_fraction * f)
        };
        frame.status == FrameStatus::NotConverged && frame.worst_residual.abs() <= bound
    }

    /// Solves a trial in load control (`lc`): per frame, flexion `fe_rad[i]` prescribed and the
    /// loads `loads_in_load_frame[i]` (N, N*mm, load frame) applied, through the arthro-scenarios
    /// trial driver (`simulate_trial`: its start strategy, time extrapolation, last solution,
    /// then seated in SI, and the friction state committed at each converged frame), the first
    /// frame from the nominal pose at the first flexion angle. Frames are taken as evenly spaced
    /// (the templates' 100 Hz). The support's sink ([`TruthParams::support_compliance_mm_per_n`])
    /// is then applied to each frame: the insert, and with it the contact, moves down the tibial
    /// axis by the compliance times the compressive axial force, which lowers SI by that much
    /// and moves the contact forces' points of application with it.
    ///
    /// # Errors
    /// [`Error::Model`] if the trial cannot be built or the contact cannot be evaluated;
    /// [`Error::FrameFailed`] for the first frame that does not converge and is not within
    /// [`TruthParams::acceptance`].
    pub fn solve_lc(
        &self,
        fe_rad: &[f64],
        loads_in_load_frame: &[Wrench],
        what: &str,
    ) -> Result<TruthSolution, Error> {
        let options = self.params.solver;
        let targets: Vec<FrameTargets> = fe_rad
            .iter()
            .zip(loads_in_load_frame)
            .map(|(&fe, w)| {
                let mut q = self.nominal;
                q.fe = fe;
                FrameTargets {
                    loads: self.params.misregistration.to_implant_frame(w),
                    coordinates: q,
                }
            })
            .collect();
        let time: Vec<f64> = (0..targets.len()).map(|i| i as f64 * 0.01).collect();
        let trial = trial_from_targets(time, &targets).map_err(|e| Error::model(what, &e))?;
        let mut start = self.nominal;
        start.fe = fe_rad.first().copied().unwrap_or(0.0);
        let driver = DriverOptions {
            solver: options,
            start: Some(start),
        };
        let sim = simulate_trial(&self.joint, &trial, &ScenarioPreset::Lc, &driver)
            .map_err(|e| Error::model(what, &e))?;
        let mut out = TruthSolution {
            coordinates: Vec::with_capacity(targets.len()),
            loads: Vec::with_capacity(targets.len()),
            iterations: sim.frames.iter().map(|f| f.iterations).collect(),
            relaxed_frames: 0,
        };
        for f in sim.failures() {
            if !self.acceptable(f, &targets[f.frame].loads) {
                return Err(Error::FrameFailed {
                    trial: what.to_string(),
                    frame: f.frame,
                    status: f.status.to_string(),
                    dof: f.worst_dof.name(),
                    residual: f.worst_residual,
                    at: String::new(),
                });
            }
            out.relaxed_frames += 1;
        }
        let series = |c: CanonicalChannel| sim.series(Series::Canonical(c));
        let (fx, fy, fz) = (
            series(CanonicalChannel::ForceMl),
            series(CanonicalChannel::ForceAp),
            series(CanonicalChannel::ForceSi),
        );
        let (mx, my, mz) = (
            series(CanonicalChannel::MomentFe),
            series(CanonicalChannel::MomentAa),
            series(CanonicalChannel::MomentIe),
        );
        for (i, mut q) in sim.coordinates().into_iter().enumerate() {
            let w =
                Wrench::from_newton_and_newton_metres([fx[i], fy[i], fz[i]], [mx[i], my[i], mz[i]]);
            // The support's sink: the insert moves by -s z, so does every contact point.
            let sink = self.params.support_compliance_mm_per_n * (-w.force.z).max(0.0);
            q.si -= sink;
            let shift = Vector3::new(0.0, 0.0, -sink);
            let w = Wrench::new(w.force, w.moment + shift.cross(&w.force));
            out.coordinates.push(q);
            out.loads
                .push(self.params.misregistration.to_load_frame(&w));
        }
        Ok(out)
    }
}

/// Moves every vertex of `insert` along its area-weighted vertex normal by minus the patch depth
/// of its compartment (`x < 0` medial); returns the new mesh and the largest displacement.
fn deviate_insert(
    insert: &TriMesh,
    wear: &[WearPatch; 2],
    spacing: f64,
) -> Result<(TriMesh, f64), Error> {
    let mut normals = vec![Vector3::zeros(); insert.vertices().len()];
    for (t, tri) in insert.triangles().iter().enumerate() {
        let a = insert.area_vector(t);
        for &v in tri {
            normals[v as usize] += a;
        }
    }
    let mut max_dev: f64 = 0.0;
    let vertices: Vec<Point3<f64>> = insert
        .vertices()
        .iter()
        .zip(&normals)
        .map(|(p, n)| {
            let comp = if p.x < 0.0 {
                Compartment::Medial
            } else {
                Compartment::Lateral
            };
            let x_k = 0.5 * spacing * comp.sign();
            let depth: f64 = wear
                .iter()
                .filter(|w| w.compartment == comp)
                .map(|w| w.depth_at(x_k, p.x, p.y))
                .sum();
            max_dev = max_dev.max(depth);
            let n = n.try_normalize(0.0).unwrap_or_else(Vector3::z);
            p - n * depth
        })
        .collect();
    let mesh = TriMesh::new(vertices, insert.triangles().to_vec())
        .map_err(|e| Error::model("deviated insert", &e))?;
    Ok((mesh, max_dev))
}
