//! Pressure maps: for ParaView, the insert with its per-triangle pressure and depth and the
//! femur placed at the pose, as two VTK XML PolyData files (`arthro-data`'s `vtk` writer),
//! shared by `arthro contact --vtp` and `arthro simulate --pressure-maps`; as a figure, an SVG
//! drawn by `arthro-plot` (`arthro contact --svg`).

use std::path::{Path, PathBuf};

use anyhow::Context;
use arthro_contact::ContactResult;
use arthro_data::vtk::{CellArray, SurfacePiece, write_vtp};
use arthro_geometry::{Pose, TriMesh};

/// The femur's file beside an insert map `map.vtp`: `map_femur.vtp`.
pub fn femur_path(map: &Path) -> PathBuf {
    let stem = map
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    map.with_file_name(format!("{stem}_femur.vtp"))
}

fn points(mesh: &TriMesh) -> Vec<[f64; 3]> {
    mesh.vertices().iter().map(|v| [v.x, v.y, v.z]).collect()
}

/// Writes the insert map to `map` and the femur at `pose` (femoral frame to tibial frame) to
/// [`femur_path`]`(map)`, both in the tibial frame in millimetres.
///
/// The insert carries three cell arrays, one value per insert triangle in the STL's order:
/// `pressure_MPa` (0 out of contact), `depth_mm` (positive in contact, negative for a gap; where
/// no femoral surface lies within the search window the gap is at least `window_mm`, and
/// `-window_mm` is written) and `in_window` (1 where the femoral surface was found within the
/// window, 0 where it was not). The femur carries none.
pub fn write_pressure_map(
    map: &Path,
    insert: &TriMesh,
    femur: &TriMesh,
    pose: &Pose,
    result: &ContactResult,
    window_mm: f64,
) -> anyhow::Result<()> {
    let depth: Vec<f64> = result
        .depth
        .iter()
        .map(|&d| if d.is_finite() { d } else { -window_mm })
        .collect();
    let in_window: Vec<f64> = result
        .depth
        .iter()
        .map(|d| if d.is_finite() { 1.0 } else { 0.0 })
        .collect();
    let insert_points = points(insert);
    write_vtp(
        map,
        &[SurfacePiece {
            points: &insert_points,
            triangles: insert.triangles(),
            cell_data: vec![
                CellArray {
                    name: "pressure_MPa",
                    values: &result.pressure,
                },
                CellArray {
                    name: "depth_mm",
                    values: &depth,
                },
                CellArray {
                    name: "in_window",
                    values: &in_window,
                },
            ],
        }],
    )
    .with_context(|| format!("writing the pressure map {}", map.display()))?;
    let placed = points(&femur.transformed(pose));
    let femur_map = femur_path(map);
    write_vtp(
        &femur_map,
        &[SurfacePiece {
            points: &placed,
            triangles: femur.triangles(),
            cell_data: vec![],
        }],
    )
    .with_context(|| format!("writing the placed femur {}", femur_map.display()))
}

/// Draws the insert's pressures of `result` as an SVG figure into `path` (written atomically).
pub fn write_pressure_svg(
    path: &Path,
    insert: &TriMesh,
    result: &ContactResult,
) -> anyhow::Result<()> {
    let points = points(insert);
    let map = arthro_plot::PressureMap {
        points: &points,
        triangles: insert.triangles(),
        pressure_mpa: &result.pressure,
        cop_mm: result.total.cop.map(|c| [c.x, c.y]),
        caption: None,
    };
    let title = format!(
        "contact pressure: {:.0} N, peak {:.2} MPa, {:.0} mm2",
        result.total.axial_force(),
        result.total.peak_pressure,
        result.total.area
    );
    let svg = arthro_plot::pressure_map_svg(&map, (640, 520), Some(&title))?;
    arthro_data::write_text_atomic(path, &svg)
        .with_context(|| format!("writing the pressure figure {}", path.display()))
}
