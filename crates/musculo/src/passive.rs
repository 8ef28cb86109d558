//! Passive knee flexion, as OpenSim-JAM's `ForsimTool` passive-flexion example runs it, and the
//! ligament recalibration of Guo et al. 2024 (slack lengths for a target strain at full
//! extension).
//!
//! # What it solves
//! The flexion coordinate (lenhart2015: `knee_flex_r`) is set to each angle of a sweep, every
//! other coordinate outside the secondary set is held (at the model's default or a given value),
//! and the secondary coordinates (the five tibiofemoral and six patellofemoral ones) are settled
//! to the static equilibrium of the model's passive forces: ligaments (Blankevoort 1991),
//! cartilage contact, generalized springs and gravity, with every muscle pulling at a constant
//! 2 % of its maximum isometric force (OpenSim-JAM's example: `constant_muscle_control` 0.02;
//! [`PassiveFlexionOptions::muscle_activation`], 0 for none); no external loads. Each angle
//! starts from the previous angle's solution.
//!
//! Why the muscles are in by default: without them nothing but the patellar tendon, the
//! patellofemoral ligaments and gravity holds the patella, and on lenhart2015 its flexion is then
//! not determined by the knee's (measured, 1 deg steps: `pf_flex_r` stays at 61.6 deg for knee
//! angles from about 20 to 60 deg, the patellar tendon slack) and 0 deg stalls at a 2.7 N
//! residual after 100 Newton iterations. With 2 % every angle converges in at most 8
//! iterations and the patella flexes 0.75 deg per degree of knee flexion.
//!
//! The residuals and their secondary Jacobian are COMAK's ([`crate::comak`]: the same
//! evaluator without reserves, external loads or COMAK's damping), and the Newton iteration is COMAK's settle step
//! (trust region 0.05 rad or 2 mm per step, backtracking on the residual's norm). An angle is
//! converged when the largest secondary generalized-force residual is below
//! [`PassiveFlexionOptions::force_tolerance`] and the largest Newton step below
//! [`PassiveFlexionOptions::step_tolerance`]; every angle reports both, converged or not.
//!
//! # How it differs from `ForsimTool`
//! OpenSim-JAM's example integrates the forward dynamics (BDF integrator, accuracy 1e-6):
//! `knee_flex_r` is held at 0 deg for 0.5 s so the knee settles, then prescribed from 0 to
//! 90 deg over 2 s (0.45 deg per 0.01 s report step), the 11 secondary coordinates free, the
//! muscles at a constant 2 % control with their passive fibre forces, `pelvis_tilt` at 90 deg
//! (the subject lying on a table), and the ligaments' damping and the secondary coordinates'
//! spring viscosity dissipating the motion. Its secondary coordinates therefore lag the flexion
//! by whatever the damping and inertia leave. Here each angle is the static equilibrium that
//! such a simulation approaches when flexed infinitely slowly: no inertia, no damping (zero
//! speeds), COMAK's muscle force (`a F_max` along the path, without Millard's force-length and
//! passive fibre terms that `ForsimTool` keeps), and the pelvis wherever
//! [`PassiveFlexionOptions::held`] puts it (the model's default, standing, unless given).
//!
//! # Recalibration
//! [`PassiveFlexion::recalibrate`] sets each bundle's slack length so that its strain at full
//! extension equals a target (Guo et al. 2024: 2 %): the knee is settled at extension, each
//! recalibrated bundle gets `L0 = L / (1 + target)` at that pose (OpenSim's
//! `setSlackLengthFromReferenceStrain`), and the knee is settled again with the new slack
//! lengths, whose strains are reported. By default this is one pass. With
//! [`RecalibrationOptions::max_iterations`] above 1 the settle and update repeat until the
//! largest `|strain - target|` at the settled pose is below [`RecalibrationOptions::tolerance`].
//! Whether that iteration converges depends on the bundles. A bundle that carries a load set
//! elsewhere cannot be recalibrated so: the patellar tendon carries the quadriceps' pull (the
//! muscles at 2 %) through the patella, so its strain at equilibrium is the one at which its
//! force balances that pull, whatever its slack length. Measured on lenhart2015: with the
//! collaterals, capsule, posterolateral corner, iliotibial band and retinacula (48 bundles;
//! neither cruciates nor patellar tendon) the largest strain error falls from 20.6 % to below
//! 0.01 % in 20 updates (a factor of about 0.8 per update); with the cruciates as well, by about
//! 0.93 per update (0.08 % after 40); with the patellar tendon among them (all 76, or the 54
//! non-cruciate bundles) it does not converge: after the first update it stays between 0.8 % and
//! 1.5 % (once 15-20 %) over 50 updates, largest on the tendon's bundles (in a damped run).
//! Newton's method on the secondary residuals with the slack lengths following the pose
//! (tried, not kept) stalls there too. The result says whether the tolerance was met; it is never assumed.
//! [`apply_slack_lengths`] writes the new values into a [`Model`].

use std::path::Path;
use std::time::Instant;

use crate::contact::ArticularContactCache;

use crate::comak::eval::{Evaluator, FrameState};
use crate::comak::{ContactSummary, SettleLimits, settle_static, summarize_contact};
use crate::error::{MusculoError, Result};
use crate::model::{Model, MotionType};
use crate::osim::write::{ComponentRef, EditReport, OsimEdit, write_edited_model};

/// lenhart2015's knee flexion coordinate.
pub const LENHART_FLEXION: &str = "knee_flex_r";

/// The name prefixes of lenhart2015's bundles that Guo et al. 2024 recalibrate to 2 % strain
/// at full extension, for [`RecalibrationOptions::bundles`]: the superficial, deep and
/// posterior (posterior oblique) MCL (`MCLs`, `MCLd`, `MCLp`), the iliotibial band (`ITB`), the
/// posterior capsule (`pCAP`), the popliteofibular ligament (`PFL`), the LCL, and the medial
/// and lateral patellofemoral ligaments (`mPFL`, `lPFL`): the paper's list of ligaments
/// without the patellar tendon (`PT`), which it models as a ligament but whose strain at
/// extension is set by the quadriceps' pull, not by its slack length (recalibrating it with
/// the others keeps the iteration from converging). 48 bundles on lenhart2015.
pub const GUO2024_RECALIBRATED: [&str; 9] = [
    "MCLs", "MCLd", "MCLp", "ITB", "pCAP", "PFL", "LCL", "mPFL", "lPFL",
];

/// lenhart2015's secondary coordinates: five tibiofemoral, six patellofemoral.
pub const LENHART_SECONDARY: [&str; 11] = [
    "knee_add_r",
    "knee_rot_r",
    "knee_tx_r",
    "knee_ty_r",
    "knee_tz_r",
    "pf_flex_r",
    "pf_rot_r",
    "pf_tilt_r",
    "pf_tx_r",
    "pf_ty_r",
    "pf_tz_r",
];

/// Settings of a passive-flexion sweep. Angles in radians, coordinate values in the model's
/// units (radians, metres).
#[derive(Debug, Clone, PartialEq)]
pub struct PassiveFlexionOptions {
    /// The swept coordinate (default `knee_flex_r`).
    pub flexion_coordinate: String,
    /// The coordinates settled at each angle (default [`LENHART_SECONDARY`]).
    pub secondary_coordinates: Vec<String>,
    /// First angle, rad (default 0).
    pub start: f64,
    /// Last angle, rad (default 90 deg).
    pub stop: f64,
    /// Angle step, rad (default 1 deg).
    pub step: f64,
    /// Coordinates held at a value other than the model's default (name, value in rad or m);
    /// a secondary coordinate listed here is its starting value at the first angle.
    pub held: Vec<(String, f64)>,
    /// Largest secondary generalized-force residual of a converged angle, N or N m (default
    /// 1e-3, COMAK's force tolerance).
    pub force_tolerance: f64,
    /// Largest Newton step of a converged angle, rad or m (default 1e-6).
    pub step_tolerance: f64,
    /// Newton iterations allowed per angle (default 400: the settle step takes Newton steps
    /// shortened to its per-coordinate bound with backtracking, and from a start that overlaps
    /// the contact (the TKA model at 7 deg tibial slope: the inlay's anterior rim 2.4 mm into
    /// the femoral component at the default pose) it needs about 200 at the first angle; the
    /// later angles, warm-started, need about 10).
    pub max_iterations: u32,
    /// Every muscle's force as a fraction of its maximum isometric force, along its path
    /// (COMAK's muscle force, no force-length or passive terms); default 0.02, the constant
    /// muscle control of OpenSim-JAM's passive-flexion example and COMAK's settle step; 0
    /// leaves the muscles out (see the module documentation for why that is not the default).
    pub muscle_activation: f64,
}

impl Default for PassiveFlexionOptions {
    fn default() -> Self {
        Self {
            flexion_coordinate: LENHART_FLEXION.into(),
            secondary_coordinates: LENHART_SECONDARY.iter().map(|s| s.to_string()).collect(),
            start: 0.0,
            stop: 90f64.to_radians(),
            step: 1f64.to_radians(),
            held: Vec::new(),
            force_tolerance: 1e-3,
            step_tolerance: 1e-6,
            max_iterations: 400,
            muscle_activation: 0.02,
        }
    }
}

/// One ligament bundle at a settled pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BundleState {
    /// Path length, m.
    pub length: f64,
    /// Strain `(L - L0) / L0`.
    pub strain: f64,
    /// Tension, N (Blankevoort 1991, zero speed).
    pub force: f64,
}

/// The settled state at one flexion angle.
#[derive(Debug, Clone, PartialEq)]
pub struct PassiveFrame {
    /// The flexion angle, rad.
    pub flexion: f64,
    /// Whether both tolerances were met.
    pub converged: bool,
    /// Newton iterations.
    pub iterations: u32,
    /// Largest secondary generalized-force residual, N or N m.
    pub residual_max: f64,
    /// The generalized force that holds the flexion coordinate at this angle against the
    /// model's passive forces and gravity (what the examiner applies), N m.
    pub holding_moment: f64,
    /// All coordinates, rad or m.
    pub q: Vec<f64>,
    /// The bundles, in [`PassiveFlexion::ligament_names`] order.
    pub ligaments: Vec<BundleState>,
    /// The contact pairs (the model's `Smith2018ArticularContactForce`s that apply force).
    pub contacts: Vec<ContactSummary>,
    /// Wall time, s.
    pub seconds: f64,
}

/// Settings of the ligament recalibration.
#[derive(Debug, Clone, PartialEq)]
pub struct RecalibrationOptions {
    /// Strain of every bundle at full extension (default 0.02, Guo et al. 2024).
    pub target_strain: f64,
    /// The flexion angle of full extension, rad (default 0).
    pub extension: f64,
    /// Largest `|strain - target|` over the recalibrated bundles at the settled extension pose
    /// of a converged recalibration (default 1e-4, strain: 0.01 %).
    pub tolerance: f64,
    /// Slack-length updates allowed (default 1, a single pass: settle, set the slack lengths,
    /// settle again; more repeat until the tolerance is met, see the module documentation).
    pub max_iterations: u32,
    /// Name prefixes of the bundles to recalibrate (`MCL`, `PT`, ...); empty (the default):
    /// every bundle. The others keep their slack lengths.
    pub bundles: Vec<String>,
}

impl Default for RecalibrationOptions {
    fn default() -> Self {
        Self {
            target_strain: 0.02,
            extension: 0.0,
            tolerance: 1e-4,
            max_iterations: 1,
            bundles: Vec::new(),
        }
    }
}

/// The outcome of [`PassiveFlexion::recalibrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Recalibration {
    /// Bundle names, in model order.
    pub names: Vec<String>,
    /// Whether each bundle was recalibrated (the others kept their slack lengths).
    pub recalibrated: Vec<bool>,
    /// Index of each bundle in [`Model::ligaments`].
    pub model_index: Vec<usize>,
    /// Slack lengths before, m.
    pub slack_before: Vec<f64>,
    /// Slack lengths after, m.
    pub slack_after: Vec<f64>,
    /// Strains at the settled extension pose before.
    pub strain_before: Vec<f64>,
    /// Strains at the settled extension pose with the new slack lengths.
    pub strain_after: Vec<f64>,
    /// Slack-length updates made.
    pub iterations: u32,
    /// Whether the last settle converged with `max |strain_after - target| <= tolerance` over
    /// the recalibrated bundles.
    pub converged: bool,
    /// Per settle, the largest `|strain - target|` over the recalibrated bundles at the
    /// settled pose (before that round's update).
    pub history: Vec<f64>,
    /// The settled extension pose with the new slack lengths.
    pub extension: PassiveFrame,
    /// All coordinates of the pose at which the last update set the slack lengths (the
    /// bundles' strain is the target there), rad or m; empty without an update.
    pub calibration_pose: Vec<f64>,
}

/// A passive-flexion problem on a model.
#[derive(Debug)]
pub struct PassiveFlexion<'m> {
    ev: Evaluator<'m>,
    q0: Vec<f64>,
    scale: Vec<f64>,
    options: PassiveFlexionOptions,
    ligament_index: Vec<usize>,
    caches: Vec<ArticularContactCache>,
}

impl<'m> PassiveFlexion<'m> {
    /// Sets the problem up.
    ///
    /// # Errors
    /// [`MusculoError::UnknownName`] for a coordinate not in the model;
    /// [`MusculoError::InvalidInput`] for the flexion coordinate among the secondary ones, a
    /// sweep that is empty or not increasing, non-positive tolerances, a ligament the
    /// evaluator refuses, a contact whose meshes cannot be read.
    pub fn new(model: &'m Model, options: PassiveFlexionOptions) -> Result<Self> {
        let coord = |name: &str| {
            model
                .coordinate_index(name)
                .ok_or_else(|| MusculoError::UnknownName {
                    kind: "coordinate",
                    name: name.to_string(),
                })
        };
        let flexion = coord(&options.flexion_coordinate)?;
        let secondary: Vec<usize> = options
            .secondary_coordinates
            .iter()
            .map(|n| coord(n))
            .collect::<Result<_>>()?;
        if secondary.contains(&flexion) {
            return Err(MusculoError::InvalidInput(format!(
                "passive flexion: `{}` is both the swept and a secondary coordinate",
                options.flexion_coordinate
            )));
        }
        let finite = options.start.is_finite() && options.stop.is_finite();
        if !(finite && options.step > 0.0 && options.stop >= options.start) {
            return Err(MusculoError::InvalidInput(format!(
                "passive flexion: the sweep {} to {} rad in steps of {} rad must increase",
                options.start, options.stop, options.step
            )));
        }
        if !(0.0..=1.0).contains(&options.muscle_activation) {
            return Err(MusculoError::InvalidInput(format!(
                "passive flexion: muscle activation {} must be within [0, 1]",
                options.muscle_activation
            )));
        }
        if !(options.force_tolerance > 0.0 && options.step_tolerance > 0.0) {
            return Err(MusculoError::InvalidInput(
                "passive flexion: the force and step tolerances must be positive".into(),
            ));
        }
        let mut q0 = model.default_coordinates();
        for (name, v) in &options.held {
            q0[coord(name)?] = *v;
        }
        let scale = secondary
            .iter()
            .map(|&c| match model.coordinates[c].motion_type {
                MotionType::Translational => 1e-3,
                _ => 1.0,
            })
            .collect();
        let ev = Evaluator::passive(
            model,
            &[flexion],
            &secondary,
            options.muscle_activation != 0.0,
        )?;
        let caches = ev.contacts.iter().map(|c| c.new_cache()).collect();
        let ligament_index = (0..model.ligaments.len())
            .filter(|&l| model.ligaments[l].applies_force)
            .collect();
        Ok(Self {
            ev,
            q0,
            scale,
            options,
            ligament_index,
            caches,
        })
    }

    /// The sweep's angles, rad: `start + k step` up to `stop` (within 1e-9 of a step).
    pub fn angles(&self) -> Vec<f64> {
        let o = &self.options;
        let n = ((o.stop - o.start) / o.step + 1e-9).floor() as usize + 1;
        (0..n).map(|k| o.start + k as f64 * o.step).collect()
    }

    /// The bundles' names (the model's ligaments that apply force, in model order).
    pub fn ligament_names(&self) -> Vec<String> {
        self.ligament_index
            .iter()
            .map(|&l| self.ev.model.ligaments[l].name.clone())
            .collect()
    }

    /// The secondary coordinates (indices into the model's coordinates).
    pub fn secondary_coordinates(&self) -> &[usize] {
        &self.ev.secondary
    }

    /// The model.
    pub fn model(&self) -> &'m Model {
        self.ev.model
    }

    /// The secondary values the sweep starts from (the held or default values).
    pub fn initial_secondary(&self) -> Vec<f64> {
        self.ev.secondary.iter().map(|&c| self.q0[c]).collect()
    }

    /// The slack lengths in use, m, in [`Self::ligament_names`] order.
    pub fn slack_lengths(&self) -> Vec<f64> {
        self.ev.ligaments.iter().map(|l| l.slack_length).collect()
    }

    /// The static state at flexion `angle` (rad).
    fn state(&self, angle: f64, s: &[f64]) -> FrameState {
        let mut q = self.q0.clone();
        q[self.ev.cons[0]] = angle;
        let n = q.len();
        FrameState {
            time: 0.0,
            q,
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            s_prev: s.to_vec(),
            dt: None,
            with_loads: false,
        }
    }

    /// Settles the secondary coordinates at flexion `angle` (rad) from `start` (secondary
    /// values, rad or m).
    ///
    /// # Errors
    /// A singular secondary Jacobian or a contact evaluation error, naming the angle.
    pub fn settle_at(&mut self, angle: f64, start: &[f64]) -> Result<PassiveFrame> {
        let clock = Instant::now();
        let st = self.state(angle, start);
        let limits = SettleLimits {
            force_tolerance: self.options.force_tolerance,
            step_threshold: self.options.step_tolerance,
            max_iterations: self.options.max_iterations,
        };
        let at = |e: MusculoError| {
            MusculoError::InvalidInput(format!(
                "passive flexion at {:.3} deg: {e}",
                angle.to_degrees()
            ))
        };
        let a = vec![self.options.muscle_activation; self.ev.muscles.len()];
        let report = settle_static(
            &self.ev,
            &st,
            start.to_vec(),
            &a,
            &[],
            &self.scale,
            limits,
            &mut self.caches,
        )
        .map_err(at)?;
        let g = self
            .ev
            .geometry(&st, &report.secondary, &mut self.caches, false)
            .map_err(at)?;
        let mut q = st.q.clone();
        for (k, &c) in self.ev.secondary.iter().enumerate() {
            q[c] = report.secondary[k];
        }
        let ligaments = self
            .ev
            .ligaments
            .iter()
            .enumerate()
            .map(|(k, lig)| BundleState {
                length: g.ligament_length[k],
                strain: (g.ligament_length[k] - lig.slack_length) / lig.slack_length,
                force: g.ligament_force[k],
            })
            .collect();
        let contacts = self
            .ev
            .contacts
            .iter()
            .zip(&g.contact)
            .map(|(p, c)| summarize_contact(p, &c.forces))
            .collect();
        Ok(PassiveFrame {
            flexion: angle,
            converged: report.converged,
            iterations: report.iterations,
            residual_max: report.residual_max,
            holding_moment: -self.ev.residual(&g, &a, &[])[0],
            q,
            ligaments,
            contacts,
            seconds: clock.elapsed().as_secs_f64(),
        })
    }

    /// The sweep: every angle of [`Self::angles`], each starting from the previous angle's
    /// solution (the first from [`Self::initial_secondary`]). `progress` is called after each
    /// angle with its index, the angle count and the frame.
    ///
    /// # Errors
    /// As [`Self::settle_at`]; an angle that does not converge is reported in its frame.
    pub fn run(
        &mut self,
        mut progress: impl FnMut(usize, usize, &PassiveFrame),
    ) -> Result<Vec<PassiveFrame>> {
        let angles = self.angles();
        let mut s = self.initial_secondary();
        let mut out = Vec::with_capacity(angles.len());
        for (k, &a) in angles.iter().enumerate() {
            let f = self.settle_at(a, &s)?;
            s = self.ev.secondary.iter().map(|&c| f.q[c]).collect();
            progress(k, angles.len(), &f);
            out.push(f);
        }
        Ok(out)
    }

    /// Recalibrates every bundle's slack length to `options.target_strain` at the settled
    /// extension pose (see the module documentation); the problem keeps the new slack lengths
    /// (a later [`Self::run`] uses them). Starts from [`Self::initial_secondary`].
    ///
    /// # Errors
    /// As [`Self::settle_at`]; [`MusculoError::InvalidInput`] for a target strain not above -1
    /// or a non-positive tolerance, or a singular Jacobian.
    pub fn recalibrate(&mut self, options: RecalibrationOptions) -> Result<Recalibration> {
        if !(options.target_strain > -1.0 && options.tolerance > 0.0) {
            return Err(MusculoError::InvalidInput(format!(
                "recalibration: target strain {} must be above -1 and tolerance {} positive",
                options.target_strain, options.tolerance
            )));
        }
        let target = options.target_strain;
        let names = self.ligament_names();
        let selected: Vec<bool> = names
            .iter()
            .map(|n| options.bundles.is_empty() || options.bundles.iter().any(|p| n.starts_with(p)))
            .collect();
        if !selected.iter().any(|&x| x) {
            return Err(MusculoError::InvalidInput(format!(
                "recalibration: no ligament's name starts with any of {:?}",
                options.bundles
            )));
        }
        let slack_before = self.slack_lengths();
        let mut s = self.initial_secondary();
        let mut history = Vec::new();
        let mut strain_before = Vec::new();
        let mut iterations = 0;
        let mut calibration_pose = Vec::new();
        let (extension, worst) = loop {
            let f = self.settle_at(options.extension, &s)?;
            s = self.ev.secondary.iter().map(|&c| f.q[c]).collect();
            let worst = f
                .ligaments
                .iter()
                .zip(&selected)
                .filter(|(_, sel)| **sel)
                .map(|(b, _)| (b.strain - target).abs())
                .fold(0.0, f64::max);
            if iterations == 0 {
                strain_before = f.ligaments.iter().map(|b| b.strain).collect();
            }
            history.push(worst);
            if (worst <= options.tolerance && f.converged) || iterations >= options.max_iterations {
                break (f, worst);
            }
            calibration_pose = f.q.clone();
            for ((lig, b), _) in self
                .ev
                .ligaments
                .iter_mut()
                .zip(&f.ligaments)
                .zip(&selected)
                .filter(|(_, sel)| **sel)
            {
                lig.slack_length = b.length / (1.0 + target);
            }
            iterations += 1;
        };
        Ok(Recalibration {
            recalibrated: selected,
            names,
            model_index: self.ligament_index.clone(),
            slack_before,
            slack_after: self.slack_lengths(),
            strain_before,
            strain_after: extension.ligaments.iter().map(|b| b.strain).collect(),
            iterations,
            converged: extension.converged && worst <= options.tolerance,
            calibration_pose,
            history,
            extension,
        })
    }
}

/// Writes the recalibrated slack lengths into `model` (its ligaments at
/// [`Recalibration::model_index`]).
///
/// # Errors
/// [`MusculoError::InvalidInput`] when `model` does not have the recalibrated bundles at those
/// indices (a different model); the model is then left unchanged.
pub fn apply_slack_lengths(model: &mut Model, recalibration: &Recalibration) -> Result<()> {
    let r = recalibration;
    // Checked whole before anything is written.
    for (&i, name) in r.model_index.iter().zip(&r.names) {
        if model.ligaments.get(i).is_none_or(|l| &l.name != name) {
            return Err(MusculoError::InvalidInput(format!(
                "recalibration: ligament `{name}` is not ligament {i} of model `{}`",
                model.name
            )));
        }
    }
    for (&i, &l0) in r.model_index.iter().zip(&r.slack_after) {
        model.ligaments[i].slack_length = l0;
    }
    Ok(())
}

/// Writes `source` (the `.osim` the recalibration ran on) to `out` with the recalibrated
/// bundles' `slack_length` set to [`Recalibration::slack_after`] (m, Rust's shortest
/// round-trip spelling) and every other byte kept ([`crate::osim::write`]). Relative mesh
/// paths resolve against `out`'s folder: write beside the source, or copy its meshes.
///
/// # Errors
/// Those of [`write_edited_model`] (the source unreadable, a bundle not in it, `out` not
/// writable).
pub fn write_recalibrated_osim(
    source: &Path,
    out: &Path,
    recalibration: &Recalibration,
) -> Result<EditReport> {
    let r = recalibration;
    let edits: Vec<OsimEdit> = r
        .names
        .iter()
        .zip(&r.slack_after)
        .zip(&r.recalibrated)
        .filter(|(_, done)| **done)
        .map(|((name, l0), _)| OsimEdit::SetProperty {
            component: ComponentRef::typed("Blankevoort1991Ligament", name.clone()),
            property: "slack_length".into(),
            value: format!("{l0}"),
        })
        .collect();
    write_edited_model(source, out, &edits)
}
