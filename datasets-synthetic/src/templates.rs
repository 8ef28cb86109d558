//! Activity templates: the knee flexion curve and the six tibial contact load components of one
//! cycle, as pure functions of the normalised cycle time `s` in `[0, 1)`.
//!
//! Every curve is a sum of smooth periodic shapes, so value and derivatives match at `s = 0` and
//! `s = 1` (the non-cyclic activities, sit-to-stand-to-sit and squat, start and end in the same
//! posture at rest, which is the same thing):
//!
//! - the normalised von Mises bump `b(s; c, w) = (e^{(cos 2 pi (s - c) - 1) / (2 pi w)^2} - m) / (1 - m)`,
//!   `m = e^{-2 / (2 pi w)^2}`: 1 at `s = c`, 0 half a cycle away, close to a Gaussian of SD
//!   `w` (cycle fractions) for small `w`;
//! - the plateau `P(s; c, h, r)`: 1 within `h` of `c`, 0 beyond `h + r`, joined by the quintic
//!   smoothstep `6u^5 - 15u^4 + 10u^3` (twice continuously differentiable).
//!
//! Loads are built as the axial force times dimensionless ratios (shear) or lever arms (moments),
//! so every load component vanishes with the axial force and a rigid-insert contact can carry it.
//! Magnitudes: peak axial force 2.6 BW walking, 3.5 BW stair descent, 2.5 BW squat and
//! sit-to-stand-to-sit (Kutzner et al. 2010, J Biomech 43:2164: average peak resultant forces
//! 261 % BW level walking, 346 % BW stair descent, 253 % BW knee bend, 246 % BW standing up,
//! 225 % BW sitting down); downhill walking 3.0 BW (our choice between walking and stair
//! descent, as issue 6 asks); shear forces about a tenth of the axial force (Kutzner 2010: "about
//! 10-20 times smaller than the axial force"); frontal-plane (AA) moments up to about 2.5 % BW m
//! (Kutzner 2010: peak-to-peak range 2.91 % BW m adduction to 1.61 % BW m abduction); flexion
//! moments up to about 3 % BW m (Kutzner 2010: -0.44 % BW m extension to 3.16 % BW m flexion);
//! IE moment up to about 10 N m in walking (issue 6). Every shape, timing, sign pattern and the
//! exact peak values of shear and moments are our choices; they are not fitted to any data set.

use std::f64::consts::PI;

use crate::Activity;

/// Gravitational acceleration used to turn body mass into body weight, m/s^2 (standard gravity).
pub const GRAVITY: f64 = 9.80665;

/// Sampling rate of every trial, Hz (CAMS-Knee's loads and kinematics are given at 100 Hz).
pub const SAMPLING_RATE_HZ: f64 = 100.0;

/// Condylar spacing (mm) used to turn a medial load share into an AA lever arm: that of the
/// ultra-congruent implant preset (`arthro_geometry::implant::ImplantPreset::UltraCongruent`, 47.5 mm).
pub const CONDYLE_SPACING_MM: f64 = 47.5;

/// The normalised periodic von Mises bump `b(s; c, w)` (see the module docs).
pub fn bump(s: f64, centre: f64, width: f64) -> f64 {
    let k = 1.0 / (2.0 * PI * width).powi(2);
    let m = (-2.0 * k).exp();
    let v = (k * ((2.0 * PI * (s - centre)).cos() - 1.0)).exp();
    (v - m) / (1.0 - m)
}

/// The periodic plateau `P(s; c, h, r)` (see the module docs).
pub fn plateau(s: f64, centre: f64, half_width: f64, ramp: f64) -> f64 {
    // Distance from the centre on the unit circle of cycle time.
    let mut d = (s - centre).rem_euclid(1.0);
    if d > 0.5 {
        d = 1.0 - d;
    }
    let u = ((half_width + ramp - d) / ramp).clamp(0.0, 1.0);
    u * u * u * (u * (6.0 * u - 15.0) + 10.0)
}

/// Per-subject scale factors of the templates (dimensionless). Drawn per subject, uniformly in
/// the documented ranges ([`SubjectFactors::RANGES`]), by [`crate::generate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubjectFactors {
    /// Scales the peak axial force.
    pub axial: f64,
    /// Scales the AP and ML shear ratios.
    pub shear: f64,
    /// Scales the AA, FE and IE lever arms.
    pub moment: f64,
    /// Scales the flexion excursion above the activity's minimum flexion.
    pub flexion: f64,
}

impl SubjectFactors {
    /// The ranges `(low, high)` of the uniform draws, in field order (axial, shear, moment,
    /// flexion): +-10 % axial and flexion, +-20 % shear and moments. Our choice: Kutzner et al.
    /// 2010 report inter-subject variation of peak forces of this order, the exact widths are
    /// not taken from any source.
    pub const RANGES: [(f64, f64); 4] = [(0.9, 1.1), (0.8, 1.2), (0.8, 1.2), (0.9, 1.1)];

    /// All factors 1 (the nominal template).
    pub const NOMINAL: SubjectFactors = SubjectFactors {
        axial: 1.0,
        shear: 1.0,
        moment: 1.0,
        flexion: 1.0,
    };
}

/// The six load components of one sample: forces in N, moments in N*m, in the arthro convention
/// (what the femur exerts on the tibial component, at the tibial origin, tibial frame of a right
/// knee; `force_si_n` negative in compression).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadSample {
    /// Force along x (+ lateral), N.
    pub force_ml_n: f64,
    /// Force along y (+ anterior), N.
    pub force_ap_n: f64,
    /// Force along z (+ superior; negative in compression), N.
    pub force_si_n: f64,
    /// Moment about x (flexion-extension), N*m.
    pub moment_fe_nm: f64,
    /// Moment about y (adduction-abduction), N*m.
    pub moment_aa_nm: f64,
    /// Moment about z (internal-external), N*m.
    pub moment_ie_nm: f64,
}

impl LoadSample {
    /// The components in canonical order (`force_ml, force_ap, force_si, moment_fe, moment_aa,
    /// moment_ie`; N and N*m).
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.force_ml_n,
            self.force_ap_n,
            self.force_si_n,
            self.moment_fe_nm,
            self.moment_aa_nm,
            self.moment_ie_nm,
        ]
    }
}

/// The activity's shape parameters (cycle fractions, degrees, BW, mm); all our choices except
/// the peak axial forces (see the module docs).
struct Shape {
    duration_s: f64,
    peak_axial_bw: f64,
    /// The two instants of peak loading (cycle fractions), used by the shear and moment shapes.
    key: [f64; 2],
}

impl Activity {
    fn shape(self) -> Shape {
        match self {
            Activity::LevelWalking => Shape {
                duration_s: 1.1,
                peak_axial_bw: 2.6,
                key: [0.15, 0.46],
            },
            Activity::DownhillWalking => Shape {
                duration_s: 1.2,
                peak_axial_bw: 3.0,
                key: [0.15, 0.45],
            },
            Activity::StairDescent => Shape {
                duration_s: 1.4,
                peak_axial_bw: 3.5,
                key: [0.15, 0.47],
            },
            Activity::SitToStand => Shape {
                duration_s: 4.0,
                peak_axial_bw: 2.5,
                key: [0.24, 0.76],
            },
            Activity::Squat => Shape {
                duration_s: 4.0,
                peak_axial_bw: 2.5,
                key: [0.42, 0.58],
            },
        }
    }

    /// The cycle duration, s (our choice: typical durations of these activities for elderly
    /// subjects with a knee replacement).
    pub fn duration_s(self) -> f64 {
        self.shape().duration_s
    }

    /// The number of samples of a trial: 100 Hz over the cycle, both ends included.
    pub fn samples(self) -> usize {
        (self.duration_s() * SAMPLING_RATE_HZ).round() as usize + 1
    }

    /// The nominal peak axial force, in body weights (see the module docs for the sources).
    pub fn peak_axial_bw(self) -> f64 {
        self.shape().peak_axial_bw
    }

    /// The minimum flexion of the nominal template (deg), to which the flexion factor is applied
    /// as `min + f (flexion - min)`.
    fn flexion_floor_deg(self) -> f64 {
        match self {
            Activity::LevelWalking | Activity::DownhillWalking => 3.0,
            Activity::StairDescent => 8.0,
            Activity::SitToStand | Activity::Squat => 5.0,
        }
    }

    /// The nominal flexion curve (deg) at normalised cycle time `s`; our choice of shape: gait
    /// with a loading-response peak and a swing peak, stair descent with deep stance flexion,
    /// sit-to-stand-to-sit from 80 deg seated, squat to 80 deg (deep flexion is
    /// limited there: beyond about 80 deg the truth solve stalls, see [`crate::truth::Acceptance`]).
    fn nominal_flexion_deg(self, s: f64) -> f64 {
        match self {
            Activity::LevelWalking => 3.0 + 15.0 * bump(s, 0.13, 0.06) + 57.0 * bump(s, 0.72, 0.1),
            Activity::DownhillWalking => {
                3.0 + 22.0 * bump(s, 0.15, 0.07) + 60.0 * bump(s, 0.72, 0.1)
            }
            Activity::StairDescent => 8.0 + 25.0 * bump(s, 0.15, 0.06) + 60.0 * bump(s, 0.62, 0.12),
            Activity::SitToStand => 80.0 - 75.0 * plateau(s, 0.5, 0.12, 0.2),
            Activity::Squat => 5.0 + 75.0 * plateau(s, 0.5, 0.05, 0.3),
        }
    }

    /// The nominal axial-force shape (arbitrary units, normalised to its peak by
    /// [`Activity::axial_bw`]).
    fn axial_shape(self, s: f64) -> f64 {
        let [k1, k2] = self.shape().key;
        match self {
            Activity::LevelWalking => {
                0.25 + 2.3 * bump(s, k1, 0.045) + 2.1 * bump(s, k2, 0.05) + 0.9 * bump(s, 0.3, 0.1)
            }
            Activity::DownhillWalking => {
                0.25 + 2.6 * bump(s, k1, 0.05) + 1.9 * bump(s, k2, 0.05) + 0.9 * bump(s, 0.3, 0.1)
            }
            Activity::StairDescent => {
                0.25 + 2.4 * bump(s, k1, 0.05) + 2.6 * bump(s, k2, 0.06) + 1.0 * bump(s, 0.3, 0.1)
            }
            Activity::SitToStand => {
                0.25 + 0.8 * plateau(s, 0.5, 0.12, 0.2)
                    + 1.5 * bump(s, k1, 0.04)
                    + 1.2 * bump(s, k2, 0.04)
            }
            Activity::Squat => 1.0 + 1.5 * plateau(s, 0.5, 0.06, 0.3),
        }
    }

    /// The nominal axial force (compressive, BW) at `s`: the shape scaled so that its maximum
    /// over the cycle (found on 2001 evenly spaced samples) is [`Activity::peak_axial_bw`].
    pub fn axial_bw(self, s: f64) -> f64 {
        let peak = (0..=2000)
            .map(|i| self.axial_shape(i as f64 / 2000.0))
            .fold(f64::MIN, f64::max);
        self.peak_axial_bw() * self.axial_shape(s) / peak
    }
}

/// One activity's template for one subject: flexion and loads as functions of `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Template {
    /// The activity.
    pub activity: Activity,
    /// Body mass, kg.
    pub body_mass_kg: f64,
    /// The subject's scale factors.
    pub factors: SubjectFactors,
}

impl Template {
    /// Flexion (deg) at normalised time `s`.
    pub fn flexion_deg(&self, s: f64) -> f64 {
        let floor = self.activity.flexion_floor_deg();
        floor + self.factors.flexion * (self.activity.nominal_flexion_deg(s) - floor)
    }

    /// The six load components at `s` (N, N*m; see [`LoadSample`]).
    ///
    /// With `F` the compressive axial force (N) and `k1`, `k2` the activity's two load peaks:
    /// - AP shear `F_y = F r_ap`, `r_ap = 0.1 (b(k1, 0.08) - b(k2, 0.08))` (anterior force on
    ///   the tibia at the first peak, posterior at the second);
    /// - ML shear `F_x = -F r_ml`, `r_ml = 0.05 (b(k1, 0.1) + b(k2, 0.1))` (medially directed);
    /// - AA moment from a medial load share `m = 0.55 + 0.1 (b(k1, 0.1) + b(k2, 0.1))`:
    ///   the resultant acts at `x = -(2m - 1) s / 2` with `s` = [`CONDYLE_SPACING_MM`], so
    ///   `M_y = -x F_z = x F`;
    /// - FE moment `M_x = F l_fe`, `l_fe = 3 + 6 phi / 90 deg` mm, `phi` the flexion angle
    ///   (larger in deep flexion);
    /// - IE moment `M_z = F l_ie`, `l_ie = 4 (b(k1, 0.07) - 0.6 b(k2, 0.07))` mm.
    ///
    /// Shear ratios are scaled by the subject's shear factor, lever arms (and the medial excess
    /// share `m - 0.5`) by the moment factor. All shapes and coefficients are our choices sized
    /// to the magnitudes in the module docs.
    pub fn loads(&self, s: f64) -> LoadSample {
        let [k1, k2] = self.activity.shape().key;
        let bw = self.body_mass_kg * GRAVITY;
        let axial = self.factors.axial * self.activity.axial_bw(s) * bw;
        let sh = self.factors.shear;
        let mo = self.factors.moment;
        let r_ap = sh * 0.1 * (bump(s, k1, 0.08) - bump(s, k2, 0.08));
        let r_ml = sh * 0.05 * (bump(s, k1, 0.1) + bump(s, k2, 0.1));
        let medial_excess = mo * (0.05 + 0.1 * (bump(s, k1, 0.1) + bump(s, k2, 0.1)));
        let x_cop = -2.0 * medial_excess * 0.5 * CONDYLE_SPACING_MM;
        let l_fe = mo * (3.0 + 6.0 * self.flexion_deg(s) / 90.0);
        let l_ie = mo * 4.0 * (bump(s, k1, 0.07) - 0.6 * bump(s, k2, 0.07));
        LoadSample {
            force_ml_n: -axial * r_ml,
            force_ap_n: axial * r_ap,
            force_si_n: -axial,
            moment_fe_nm: axial * l_fe / 1000.0,
            moment_aa_nm: axial * x_cop / 1000.0,
            moment_ie_nm: axial * l_ie / 1000.0,
        }
    }

    /// The sample times of the trial (s): `i / 100 Hz`, `i = 0 ..` [`Activity::samples`].
    pub fn times_s(&self) -> Vec<f64> {
        (0..self.activity.samples())
            .map(|i| i as f64 / SAMPLING_RATE_HZ)
            .collect()
    }

    /// The normalised cycle time of sample `i`: `i / (samples - 1)`.
    pub fn normalised_time(&self, i: usize) -> f64 {
        i as f64 / (self.activity.samples() - 1) as f64
    }
}
