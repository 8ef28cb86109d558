//! The initial gaps of the placed TKA components ([`TkaGaps`]).

use nalgebra::{Isometry3, Point3, Translation3, Vector3};

use super::{
    CAMS_FEMUR_STL, ComponentPlacement, FEMUR_BODY, PATELLA_BODY, TIBIA_BODY, TkaImplant,
    TkaPlacement, body_frame,
};
use crate::error::{MusculoError, Result};
use crate::kinematics::Kinematics;
use crate::model::Model;

/// The initial gaps between the components at the model's default pose (mm; negative is
/// overlap): for each tibiofemoral compartment the smallest signed distance from an inlay vertex
/// of that side (component `x < 0` medial, `x > 0` lateral, right knee) to the femoral surface,
/// and the same from the button's dome to the femoral surface. The signed distance of a point is
/// its height above the plane of the nearest femoral triangle (by centroid), along that
/// triangle's outward normal: exact on a flat patch, within the triangles' sagitta elsewhere.
/// Each gap comes with the point where it is smallest, in its component's frame (mm): with the
/// CAMS-Knee Innex inlay at zero slope that is on the raised anterior rim, not in the dish.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TkaGaps {
    /// Medial tibiofemoral gap (mm).
    pub medial_mm: f64,
    /// Where it is smallest: an inlay vertex in the inlay's frame (mm).
    pub medial_at_mm: Point3<f64>,
    /// Lateral tibiofemoral gap (mm).
    pub lateral_mm: f64,
    /// Where it is smallest: an inlay vertex in the inlay's frame (mm).
    pub lateral_at_mm: Point3<f64>,
    /// Patellofemoral gap (mm).
    pub patellofemoral_mm: f64,
    /// Where it is smallest: a dome vertex in the button's frame (mm).
    pub patellofemoral_at_mm: Point3<f64>,
}
/// The initial gaps of the placed components at `model`'s default pose ([`TkaGaps`]).
///
/// # Errors
/// [`MusculoError::UnknownName`] if the model lacks `femur_distal_r`, `tibia_proximal_r` or
/// `patella_r`.
pub fn initial_gaps(
    model: &Model,
    implant: &TkaImplant,
    placement: &TkaPlacement,
) -> Result<TkaGaps> {
    let kin = Kinematics::new(model, &model.default_coordinates())?;
    let pose = |body: &str, p: &ComponentPlacement| -> Result<Isometry3<f64>> {
        Ok(kin.frame_pose(body_frame(model, body)?) * p.isometry())
    };
    let to_mm = |iso: Isometry3<f64>| {
        Isometry3::from_parts(
            Translation3::from(iso.translation.vector * 1000.0),
            iso.rotation,
        )
    };
    let femur = to_mm(pose(FEMUR_BODY, &placement.femoral)?);
    let inlay = to_mm(pose(TIBIA_BODY, &placement.tibial_with_slope())?);
    let button = to_mm(pose(PATELLA_BODY, &placement.patellar)?);
    // Femoral triangle centroids and outward normals in ground (mm).
    let f = &implant.femoral_mm;
    let planes: Vec<(Vector3<f64>, Vector3<f64>)> = (0..f.len())
        .filter_map(|t| {
            let n = f.normal(t)?;
            Some(((femur * f.centroid(t)).coords, femur.rotation * n))
        })
        .collect();
    if planes.is_empty() {
        return Err(MusculoError::InvalidInput(format!(
            "{}: the femoral component's surface has no triangle of non-zero area",
            implant.dir.join(CAMS_FEMUR_STL).display()
        )));
    }
    let gap = |p: Vector3<f64>| -> f64 {
        planes
            .iter()
            .min_by(|a, b| {
                (a.0 - p)
                    .norm_squared()
                    .total_cmp(&(b.0 - p).norm_squared())
            })
            .map_or(f64::INFINITY, |(c, n)| (p - c).dot(n))
    };
    let smallest = |points: &mut dyn Iterator<Item = &Point3<f64>>, pose: &Isometry3<f64>| {
        points.map(|v| (gap((pose * v).coords), *v)).fold(
            (f64::INFINITY, Point3::origin()),
            |a, b| {
                if b.0 < a.0 { b } else { a }
            },
        )
    };
    let side = |sign: f64| {
        smallest(
            &mut implant
                .inlay_mm
                .vertices()
                .iter()
                .filter(|v| v.x * sign > 0.0),
            &inlay,
        )
    };
    let (medial_mm, medial_at_mm) = side(-1.0);
    let (lateral_mm, lateral_at_mm) = side(1.0);
    let (patellofemoral_mm, patellofemoral_at_mm) =
        smallest(&mut implant.button.dome().vertices().iter(), &button);
    Ok(TkaGaps {
        medial_mm,
        medial_at_mm,
        lateral_mm,
        lateral_at_mm,
        patellofemoral_mm,
        patellofemoral_at_mm,
    })
}
