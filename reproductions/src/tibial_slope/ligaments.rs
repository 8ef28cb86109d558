//! The ligaments of the joint-level model: the bundles of Guo et al. 2024 that cross the
//! tibiofemoral joint (sMCL, dMCL, POL, LCL, PFL, posterior capsule, ITB), as straight
//! Blankevoort 1991 springs ([`arthro::scenarios::Ligament`]).
//!
//! # Sources
//!
//! Attachments and stiffnesses are those of the COMAK `lenhart2015` model (Lenhart et al.
//! 2015, the model file of opensim-jam), copied with their provenance into
//! `reproductions/data/lenhart2015_ligaments.csv`; transition strain 0.06 (the
//! `Blankevoort1991Ligament` default, which that model uses). papers.md C names Smith et al.
//! 2016 for the stiffnesses and reference strains; we could not find that paper's table in the
//! sources we searched, so the stiffnesses are the model file's and every bundle gets the
//! papers.md C strain. Slack lengths: 2 % strain at full extension (papers.md C), set once in the
//! bone frame and kept for every slope, since the slope is a change of the implant, not of the
//! soft tissue (our reading).
//!
//! # Placement (our choices)
//!
//! The `lenhart2015` attachments are in its `femur_distal_r` / `tibia_proximal_r` frames
//! (x anterior, y superior, z lateral, metres), which we assume coincide at full extension at
//! one point `K`, the knee origin of that model. Our frames are +x lateral, +y anterior,
//! +z superior (mm), so a `lenhart2015` vector `(x, y, z)` becomes `1000 (z, x, y)`.
//!
//! - `K` is put on the femoral component's flexion axis: the centre of its posterior condylar
//!   arcs, `(R_d - R_p) (0, -sin t, -cos t)` in the femoral frame (18 mm from the femoral
//!   origin at t = 25 deg for the ultra-congruent preset). The cylindrical flexion axis of the
//!   knee passes through the centres of the posterior femoral condyles (Hollister et al. 1993,
//!   Clin Orthop 290:259; Churchill et al. 1998, Clin Orthop 356:111), and a femoral component
//!   replaces the condyles at their place; the `lenhart2015` collateral attachments lie 0-17 mm
//!   proximal of `K`, as the epicondyles lie over that axis.
//! - Full extension is the pose at which the femoral axes are parallel to the tibial bone axes,
//!   the femoral origin at the component's nominal contact height (`si` = distal radius) on the
//!   baseline component; `K` is fixed to the tibial bone there.
//! - The ITB runs pelvis -> `femur_r` -> `tibia_r` in `lenhart2015`; we keep its knee-crossing
//!   segment: from its `femur_r` via point (greater trochanter), placed by taking the `femur_r`
//!   origin (the hip centre) [`FEMUR_LENGTH_MM`] proximal of `K` along the femoral long axis,
//!   to its `tibia_r` point (Gerdy's tubercle), taking `tibia_r` to coincide with
//!   `tibia_proximal_r`. Both are our choices (approximate: they ignore the femoral shaft's
//!   inclination and any offset between the two tibial frames).
//! - Wrapping surfaces of the `.osim` (around the tibia for the MCL, over the condyles for the
//!   capsule) are not modelled: every bundle is a straight line.

use arthro::contact::nalgebra::Vector3;
use arthro::geometry::implant::ImplantParams;
use arthro::scenarios::{BlankevoortLaw, Ligament};

use super::transform::SlopeTransform;
use crate::Error;

/// The bundle table (see the module documentation).
const TABLE: &str = include_str!("../../data/lenhart2015_ligaments.csv");

/// Transition strain of every bundle (the OpenSim `Blankevoort1991Ligament` default, used by
/// `lenhart2015`).
pub const TRANSITION_STRAIN: f64 = 0.06;

/// Strain of every bundle at full extension (papers.md C: slack lengths set for 2 % strain).
pub const REFERENCE_STRAIN: f64 = 0.02;

/// Hip centre to `K` along the femoral long axis, mm (our choice, for the ITB only: the femur
/// length of the generic OpenSim lower-limb models is about 0.4 m).
pub const FEMUR_LENGTH_MM: f64 = 400.0;

/// One bundle: femoral attachment in the femoral frame, tibial attachment in the tibial bone
/// frame (mm), stiffness and slack length.
#[derive(Debug, Clone, PartialEq)]
pub struct Bundle {
    /// The ligament it belongs to (`sMCL`, `dMCL`, `POL`, `LCL`, `PFL`, `pCAP`, `ITB`).
    pub ligament: String,
    /// The bundle's name in `lenhart2015` (`MCLs1`, ...).
    pub name: String,
    /// Stiffness, N per unit strain.
    pub stiffness_n: f64,
    /// Femoral attachment, femoral frame, mm.
    pub femoral_mm: Vector3<f64>,
    /// Tibial attachment, tibial bone frame, mm.
    pub tibial_bone_mm: Vector3<f64>,
    /// Slack length, mm (2 % strain at full extension).
    pub slack_length_mm: f64,
}

/// A `lenhart2015` vector (x anterior, y superior, z lateral; m) in arthro's axes (mm).
pub fn from_opensim_m(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[2], v[0], v[1]) * 1000.0
}

/// `K` in the femoral frame: the centre of the posterior condylar arcs (module docs), mm.
pub fn knee_origin_in_femur(params: &ImplantParams) -> Vector3<f64> {
    let f = &params.femur;
    let t = f.transition_deg.to_radians();
    Vector3::new(0.0, -t.sin(), -t.cos()) * (f.distal_radius_mm - f.posterior_radius_mm)
}

/// The femoral origin in the tibial bone frame at full extension (module docs), mm.
pub fn femoral_origin_at_extension(
    params: &ImplantParams,
    baseline: &SlopeTransform,
) -> Vector3<f64> {
    baseline.bone_from_component() * Vector3::new(0.0, 0.0, params.femur.distal_radius_mm)
}

/// One row of the table as written (OpenSim frame, metres).
struct RawRow {
    ligament: String,
    name: String,
    stiffness_n: f64,
    femur_frame: String,
    femur_m: [f64; 3],
    tibia_frame: String,
    tibia_m: [f64; 3],
}

fn parse_row(line: usize, row: &str) -> Result<RawRow, Error> {
    let bad = |what: &str| {
        Error::Input(format!(
            "data/lenhart2015_ligaments.csv line {}: {what}",
            line + 1
        ))
    };
    let cells: Vec<&str> = row.split(',').map(str::trim).collect();
    if cells.len() != 11 {
        return Err(bad("expected 11 cells"));
    }
    let num = |i: usize| -> Result<f64, Error> {
        cells[i]
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(&format!("cell {} is not a finite number", i + 1)))
    };
    Ok(RawRow {
        ligament: cells[0].to_string(),
        name: cells[1].to_string(),
        stiffness_n: num(2)?,
        femur_frame: cells[3].to_string(),
        femur_m: [num(4)?, num(5)?, num(6)?],
        tibia_frame: cells[7].to_string(),
        tibia_m: [num(8)?, num(9)?, num(10)?],
    })
}

/// The bundles of the table placed on the implant `params`, slack lengths for
/// [`REFERENCE_STRAIN`] at full extension on the component at `baseline`.
///
/// # Errors
/// [`Error::Input`] if the bundled table is malformed (a bug of this crate) or a bundle has
/// zero length at full extension.
pub fn bundles(params: &ImplantParams, baseline: &SlopeTransform) -> Result<Vec<Bundle>, Error> {
    let k_f = knee_origin_in_femur(params);
    let origin = femoral_origin_at_extension(params, baseline);
    // Full extension: femoral axes parallel to the bone axes, so femoral-frame vectors are
    // bone-frame vectors; K is fixed to the bone there.
    let k_b = origin + k_f;
    let mut out = Vec::new();
    for (i, line) in TABLE.lines().enumerate() {
        let line_t = line.trim();
        if line_t.is_empty() || line_t.starts_with('#') || line_t.starts_with("ligament,") {
            continue;
        }
        let RawRow {
            ligament,
            name,
            stiffness_n,
            femur_frame,
            femur_m,
            tibia_frame,
            tibia_m,
        } = parse_row(i, line_t)?;
        let femoral_mm = match femur_frame.as_str() {
            "femur_distal_r" => k_f + from_opensim_m(femur_m),
            "femur_r" => k_f + Vector3::new(0.0, 0.0, FEMUR_LENGTH_MM) + from_opensim_m(femur_m),
            other => {
                return Err(Error::Input(format!(
                    "bundle {name}: unknown femur frame {other}"
                )));
            }
        };
        let tibial_bone_mm = match tibia_frame.as_str() {
            "tibia_proximal_r" | "tibia_r" => k_b + from_opensim_m(tibia_m),
            other => {
                return Err(Error::Input(format!(
                    "bundle {name}: unknown tibia frame {other}"
                )));
            }
        };
        let length = (origin + femoral_mm - tibial_bone_mm).norm();
        if length.is_nan() || length <= 1e-6 {
            return Err(Error::Input(format!(
                "bundle {name}: zero length at full extension"
            )));
        }
        out.push(Bundle {
            ligament,
            name,
            stiffness_n,
            femoral_mm,
            tibial_bone_mm,
            slack_length_mm: length / (1.0 + REFERENCE_STRAIN),
        });
    }
    Ok(out)
}

/// The arthro ligament of `bundle` on the component at `slope` (tibial attachment in the
/// component frame, [`SlopeTransform::bone_point_in_component`]).
///
/// # Errors
/// [`Error::Input`] if the law or the slack length is refused (not finite, not positive).
pub fn ligament(bundle: &Bundle, slope: &SlopeTransform) -> Result<Ligament, Error> {
    let invalid =
        |e: arthro::scenarios::ScenarioError| Error::Input(format!("{}: {e}", bundle.name));
    let law = BlankevoortLaw::new(bundle.stiffness_n, TRANSITION_STRAIN).map_err(invalid)?;
    Ligament::with_slack_length(
        law,
        bundle.femoral_mm,
        slope.bone_point_in_component(&bundle.tibial_bone_mm),
        bundle.slack_length_mm,
    )
    .map_err(invalid)
}

#[cfg(test)]
mod tests {
    use super::*;
    use arthro::geometry::JointCoordinates;
    use arthro::geometry::implant::ImplantPreset;

    fn setup() -> (ImplantParams, Vec<Bundle>) {
        let params = ImplantPreset::UltraCongruent.params();
        let b = bundles(&params, &SlopeTransform::k5r(7.0)).unwrap();
        (params, b)
    }

    #[test]
    fn the_table_holds_the_seven_ligaments_of_the_paper() {
        let (_, b) = setup();
        assert_eq!(b.len(), 34);
        for name in ["sMCL", "dMCL", "POL", "LCL", "PFL", "pCAP", "ITB"] {
            assert!(b.iter().any(|x| x.ligament == name), "{name}");
        }
        // Medial structures medial (x < 0), lateral ones lateral, as in the .osim (z sign; the
        // distal sMCL lies only 11-22 mm medial, on the narrowing tibial shaft).
        for x in &b {
            match x.ligament.as_str() {
                "sMCL" | "dMCL" | "POL" => assert!(x.tibial_bone_mm.x < -10.0, "{}", x.name),
                "LCL" | "PFL" | "ITB" => assert!(x.tibial_bone_mm.x > 30.0, "{}", x.name),
                _ => {}
            }
        }
    }

    #[test]
    fn opensim_axes_map_to_lateral_anterior_superior() {
        // lenhart2015: x anterior, y superior, z lateral (m).
        let v = from_opensim_m([0.001, 0.002, 0.003]);
        assert!((v - Vector3::new(3.0, 1.0, 2.0)).norm() < 1e-12);
    }

    #[test]
    fn every_bundle_is_at_two_percent_strain_at_full_extension_on_every_slope() {
        // Full extension relative to the bone is, on the component at slope s, flexion -s with
        // the femoral origin at Rx(-s) Rx(7 deg) (0, 0, 37) = (0, 37 sin(s - 7), 37 cos(s - 7))
        // (JCS translations are the origin's x, y, z when AA = IE = 0). The strain there must be
        // the reference strain exactly (rigid motion of the whole joint), whatever the slope.
        let (params, b) = setup();
        let r = params.femur.distal_radius_mm;
        for s in [-5.0f64, 7.0, 19.0] {
            let t = SlopeTransform::k5r(s);
            let d = (s - 7.0).to_radians();
            let q = JointCoordinates {
                fe: -s.to_radians(),
                ap: r * d.sin(),
                si: r * d.cos(),
                ..JointCoordinates::default()
            };
            for x in &b {
                let lig = ligament(x, &t).unwrap();
                let strain = lig.state(&q).strain;
                // Rounding of lengths of 30-400 mm.
                assert!(
                    (strain - REFERENCE_STRAIN).abs() < 1e-12,
                    "{} at {s}: {strain}",
                    x.name
                );
            }
        }
    }

    #[test]
    fn knee_origin_is_the_posterior_arc_centre() {
        let params = ImplantPreset::UltraCongruent.params();
        let k = knee_origin_in_femur(&params);
        // (37 - 19) mm at 25 deg, posterior and distal of the femoral origin.
        let t = 25f64.to_radians();
        assert!((k - Vector3::new(0.0, -18.0 * t.sin(), -18.0 * t.cos())).norm() < 1e-12);
    }
}
