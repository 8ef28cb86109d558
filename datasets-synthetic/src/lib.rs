//! # datasets-synthetic
//!
//! Seeded generator of CAMS-Knee-like trials. The real CAMS-Knee data (Taylor et al. 2017) are
//! available on request only, so the reproductions run on synthetic trials made from a documented
//! truth model:
//!
//! 1. [`templates`]: per activity a flexion curve and the six tibial contact load components
//!    (magnitudes of instrumented knees, Kutzner et al. 2010), scaled per subject by seeded
//!    factors;
//! 2. [`truth`]: the true kinematics are the load-control (`lc`) equilibrium of those loads on a
//!    truth implant (the ultra-congruent preset with a creep-and-wear deviation of the insert,
//!    friction 0.04 and a softer foundation on a compliant support, after the paper's FE model),
//!    and the true loads are its contact wrench, reported in a slightly misregistered load frame;
//! 3. [`measurement`]: the measured trial adds seeded fluoroscopy and telemetry errors
//!    ([`ErrorModel`], with a kinematic scale for half- and double-error runs);
//! 4. [`generate_all`] writes `DIR/true/<subject>_<activity>.csv|.sto` and
//!    `DIR/measured/...` for the 29 trials; [`ensure_dataset`] does so into a cache directory
//!    when its stamp is missing or stale.
//! 5. Other error models (the sensitivity study's half and double kinematic error) share the
//!    truth: [`ensure_measured`] keeps `DIR/true` once and writes each error model's measured
//!    trials into their own `DIR/<measured_dir_name>` (for example
//!    `DIR/measured-kinematic-x0.5`), drawn from the true files with the seeds of
//!    [`generate_all`] ([`write_measured`]), so they are byte-identical to a full generation
//!    with that error model at a fraction of its cost.
//!
//! Cache layout (`DIR`, e.g. [`default_cache_dir`]):
//!
//! ```text
//! DIR/dataset-stamp.txt                  truth and nominal measurements (Options::stamp, written last)
//! DIR/true/<subject>_<activity>.csv|.sto the true trials, shared by every error model
//! DIR/measured/...                       measured, default ErrorModel
//! DIR/measured-kinematic-x0.5/...        measured, ErrorModel::with_kinematic_scale(0.5)
//! DIR/measured-kinematic-x0.5/dataset-stamp.txt  its Options::stamp, written last
//! ```
//!
//! Beside these, [`squat`] makes a double-leg squat for an OpenSim model with lenhart2015's
//! coordinate names (coordinates, ground reaction forces and external loads in OpenSim-JAM's
//! walking layout, and the pelvis residuals of inverse dynamics on them).
//!
//! Every parameter and its source (or "our choice") is listed in the crate README.
//!
//! ```
//! use datasets_synthetic::{Activity, SUBJECTS, trial_count};
//! use datasets_synthetic::templates::{SubjectFactors, Template};
//!
//! assert_eq!(SUBJECTS.len(), 6);
//! assert_eq!(trial_count(), 29);
//! // K5R's walking template peaks at 2.6 BW of axial force (Kutzner et al. 2010: 261 % BW).
//! let t = Template { activity: Activity::LevelWalking, body_mass_kg: 95.6, factors: SubjectFactors::NOMINAL };
//! let peak = (0..t.activity.samples())
//!     .map(|i| -t.loads(t.normalised_time(i)).force_si_n)
//!     .fold(0.0, f64::max);
//! assert!((peak / (95.6 * 9.80665) - 2.6).abs() < 0.01);
//! ```
#![deny(missing_docs)]

mod error;
pub mod generate;
pub mod measurement;
pub mod squat;
pub mod templates;
pub mod truth;

pub use error::Error;
pub use generate::{
    DatasetDirs, GeneratedTrial, Options, Summary, default_cache_dir, ensure_dataset,
    ensure_dataset_with, ensure_measured, generate_all, measured_dir_name, trial_list, trial_stem,
    write_measured,
};
pub use measurement::ErrorModel;
pub use truth::{Acceptance, TruthModel, TruthParams};

/// A knee side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Left knee (mirrored in x at the I/O boundary).
    Left,
    /// Right knee.
    Right,
}

/// The activities of the CAMS-Knee protocol used by the LDCS paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activity {
    /// Level walking.
    LevelWalking,
    /// Downhill walking.
    DownhillWalking,
    /// Stair descent.
    StairDescent,
    /// Sit-to-stand-to-sit.
    SitToStand,
    /// Squat.
    Squat,
}

impl Activity {
    /// All five activities.
    pub const ALL: [Activity; 5] = [
        Activity::LevelWalking,
        Activity::DownhillWalking,
        Activity::StairDescent,
        Activity::SitToStand,
        Activity::Squat,
    ];

    /// The file-name form: `level_walking`, `downhill_walking`, `stair_descent`,
    /// `sit_to_stand`, `squat`.
    pub fn name(self) -> &'static str {
        match self {
            Activity::LevelWalking => "level_walking",
            Activity::DownhillWalking => "downhill_walking",
            Activity::StairDescent => "stair_descent",
            Activity::SitToStand => "sit_to_stand",
            Activity::Squat => "squat",
        }
    }

    /// The metadata form: `level walking`, ..., `sit-to-stand-to-sit`, `squat`.
    pub fn label(self) -> &'static str {
        match self {
            Activity::LevelWalking => "level walking",
            Activity::DownhillWalking => "downhill walking",
            Activity::StairDescent => "stair descent",
            Activity::SitToStand => "sit-to-stand-to-sit",
            Activity::Squat => "squat",
        }
    }
}

/// A synthetic subject: name as in CAMS-Knee, side, body mass (kg) and whether a downhill
/// walking trial exists.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Subject {
    /// CAMS-Knee-style name, e.g. `K5R`.
    pub name: &'static str,
    /// Side of the instrumented knee.
    pub side: Side,
    /// Body mass (kg). K5R's 95.6 kg is from Guo et al. 2024; the others are synthetic choices.
    pub mass_kg: f64,
    /// Whether the subject has a downhill walking trial (one subject has none, as in CAMS-Knee).
    pub has_downhill: bool,
}

/// The six synthetic subjects: names and sides as in CAMS-Knee; K5R's 95.6 kg is from Guo et
/// al. 2024; every other mass is our synthetic choice (not the CAMS-Knee subject's), and so is
/// which subject lacks the downhill walk (K7L).
pub const SUBJECTS: [Subject; 6] = [
    Subject {
        name: "K1L",
        side: Side::Left,
        mass_kg: 100.0,
        has_downhill: true,
    },
    Subject {
        name: "K2L",
        side: Side::Left,
        mass_kg: 92.0,
        has_downhill: true,
    },
    Subject {
        name: "K3R",
        side: Side::Right,
        mass_kg: 85.0,
        has_downhill: true,
    },
    Subject {
        name: "K5R",
        side: Side::Right,
        mass_kg: 95.6,
        has_downhill: true,
    },
    Subject {
        name: "K7L",
        side: Side::Left,
        mass_kg: 80.0,
        has_downhill: false,
    },
    Subject {
        name: "K8L",
        side: Side::Left,
        mass_kg: 78.0,
        has_downhill: true,
    },
];

/// The number of trials: every activity of every subject, less the missing downhill walks.
pub fn trial_count() -> usize {
    SUBJECTS
        .iter()
        .map(|s| Activity::ALL.len() - usize::from(!s.has_downhill))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ldcs_paper_has_29_trials() {
        // LDCS paper: six subjects, five activities, downhill walking missing for one: 29.
        assert_eq!(trial_count(), 29);
    }

    #[test]
    fn k5r_is_the_tibial_slope_subject() {
        let k5r = SUBJECTS.iter().find(|s| s.name == "K5R").unwrap();
        assert_eq!(k5r.side, Side::Right);
        assert_eq!(k5r.mass_kg, 95.6);
    }
}
