//! The contact table of `arthro comak` and `arthro passive-flexion`: per contact pair, columns
//! prefixed by the pair's name without `_contact` (`tf_`, `pf_`), the unit as a suffix.

use arthro_data::Trial;

use super::ContactSummary;
use crate::error::Result;

/// The table of `frames` (one slice of contact summaries per row, the same pairs in each) at
/// `time`: total force on the casting mesh (`<pair>_force_{x,y,z}_N`), the medial and lateral
/// shares (`<pair>_medial_force_x_N`, ...), the centre of pressure (`<pair>_cop_{x,y,z}_m`, NaN
/// without contact), peak pressure (`<pair>_peak_pressure_MPa`) and area (`<pair>_area_mm2`).
///
/// # Errors
/// [`crate::MusculoError::Data`] when `time` and `frames` differ in length.
pub fn contact_table(time: Vec<f64>, frames: &[&[ContactSummary]]) -> Result<Trial> {
    let mut t = Trial::new(time)?;
    let npairs = frames.first().map_or(0, |f| f.len());
    let axes = ["x", "y", "z"];
    for p in 0..npairs {
        let name = &frames[0][p].name;
        let pre = name.strip_suffix("_contact").unwrap_or(name).to_string();
        let col = |f: &dyn Fn(&ContactSummary) -> f64| frames.iter().map(|c| f(&c[p])).collect();
        for (a, ax) in axes.iter().enumerate() {
            t.push_channel(format!("{pre}_force_{ax}_N"), "N", col(&|c| c.force[a]))?;
        }
        for side in ["medial", "lateral"] {
            for (a, ax) in axes.iter().enumerate() {
                t.push_channel(
                    format!("{pre}_{side}_force_{ax}_N"),
                    "N",
                    col(&|c| {
                        if side == "medial" {
                            c.medial_force[a]
                        } else {
                            c.lateral_force[a]
                        }
                    }),
                )?;
            }
        }
        for (a, ax) in axes.iter().enumerate() {
            t.push_channel(
                format!("{pre}_cop_{ax}_m"),
                "m",
                col(&|c| c.centre_of_pressure.map_or(f64::NAN, |v| v[a])),
            )?;
        }
        t.push_channel(
            format!("{pre}_peak_pressure_MPa"),
            "MPa",
            col(&|c| c.peak_pressure * 1e-6),
        )?;
        t.push_channel(format!("{pre}_area_mm2"), "mm^2", col(&|c| c.area * 1e6))?;
    }
    Ok(t)
}
