//! VTK XML files for ParaView: triangle surfaces with per-triangle values (`.vtp`, VTK XML
//! PolyData) and time series of such files (`.pvd`, ParaView's collection format), the files
//! OpenSim-JAM's users open its contact output in.
//!
//! The data are written as ASCII with the shortest decimal that reads back as the same `f64` (Rust's `{:?}`: `0.5`, `1e-300`), so a
//! value read back (by ParaView, by VTK's Python readers, by any XML parser) is the value that
//! was written, bit for bit. VTK's ASCII reader parses with C++ streams, which do not read `inf`
//! or `nan`: a non-finite value is an error here, not a file ParaView cannot open.
//!
//! ```
//! use arthro_data::vtk::{CellArray, PvdEntry, SurfacePiece, write_pvd, write_vtp};
//!
//! // One triangle with its pressure, and a two-frame series.
//! let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
//! let triangles = [[0, 1, 2]];
//! let pressure = [2.5];
//! let piece = SurfacePiece {
//!     points: &points,
//!     triangles: &triangles,
//!     cell_data: vec![CellArray { name: "pressure_MPa", values: &pressure }],
//! };
//! let dir = tempfile::tempdir()?;
//! write_vtp(&dir.path().join("frame_0.vtp"), &[piece.clone()])?;
//! write_vtp(&dir.path().join("frame_1.vtp"), &[piece])?;
//! write_pvd(
//!     &dir.path().join("series.pvd"),
//!     &[PvdEntry { time: 0.0, file: "frame_0.vtp", part: 0 },
//!       PvdEntry { time: 0.01, file: "frame_1.vtp", part: 0 }],
//! )?;
//! let text = std::fs::read_to_string(dir.path().join("frame_0.vtp"))?;
//! assert!(text.contains(r#"<DataArray type="Float64" Name="pressure_MPa" format="ascii">"#));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::io::Write;
use std::path::Path;

use crate::atomic::write_atomic;
use crate::error::DataError;

/// One named value per triangle of a [`SurfacePiece`] (VTK cell data), in the unit its name
/// carries (`pressure_MPa`, `depth_mm`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellArray<'a> {
    /// The array's name as ParaView shows it: letters, digits and `_` only.
    pub name: &'a str,
    /// One value per triangle, in the piece's triangle order; finite.
    pub values: &'a [f64],
}

/// A triangle surface: points (in the file's length unit, which the caller states in its own
/// documentation; arthro writes millimetres), triangles as three 0-based point indices, and
/// per-triangle arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfacePiece<'a> {
    /// Vertex coordinates, finite.
    pub points: &'a [[f64; 3]],
    /// Triangles as indices into [`Self::points`].
    pub triangles: &'a [[u32; 3]],
    /// Per-triangle arrays; every piece of one file must carry the same names (VTK appends
    /// pieces into one data set).
    pub cell_data: Vec<CellArray<'a>>,
}

/// One time step of a `.pvd` collection: its time (s) and its `.vtp` file, relative to the
/// `.pvd` file's directory as ParaView resolves it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PvdEntry<'a> {
    /// Time of the step (s), finite.
    pub time: f64,
    /// The step's file, relative to the collection file.
    pub file: &'a str,
    /// The part the file is of (ParaView shows each part as one block: e.g. 0 the insert, 1
    /// the femur); entries of one time share it.
    pub part: u32,
}

fn invalid(path: &Path, message: String) -> DataError {
    DataError::CannotWrite {
        path: path.to_path_buf(),
        message,
    }
}

fn check_name(path: &Path, name: &str) -> Result<(), DataError> {
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(invalid(
            path,
            format!("cell array name {name:?}: use letters, digits and `_` only"),
        ));
    }
    Ok(())
}

fn check_finite(path: &Path, what: &str, index: usize, v: f64) -> Result<(), DataError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(
            path,
            format!("{what} {index} is {v}: VTK's ASCII reader cannot read a non-finite value"),
        ))
    }
}

/// Checks a piece against the rules of [`write_vtp`].
fn check_piece(
    path: &Path,
    k: usize,
    piece: &SurfacePiece,
    first: &SurfacePiece,
) -> Result<(), DataError> {
    let n = piece.points.len();
    for (i, p) in piece.points.iter().enumerate() {
        for &x in p {
            check_finite(path, &format!("piece {k}: point"), i, x)?;
        }
    }
    for (t, tri) in piece.triangles.iter().enumerate() {
        if let Some(&bad) = tri.iter().find(|&&v| v as usize >= n) {
            return Err(invalid(
                path,
                format!("piece {k}: triangle {t} names point {bad} of {n}"),
            ));
        }
    }
    for a in &piece.cell_data {
        check_name(path, a.name)?;
        if a.values.len() != piece.triangles.len() {
            return Err(invalid(
                path,
                format!(
                    "piece {k}: cell array `{}` has {} values for {} triangles",
                    a.name,
                    a.values.len(),
                    piece.triangles.len()
                ),
            ));
        }
        for (i, &v) in a.values.iter().enumerate() {
            check_finite(path, &format!("piece {k}: `{}` of triangle", a.name), i, v)?;
        }
    }
    let names = |p: &SurfacePiece| {
        p.cell_data
            .iter()
            .map(|a| a.name.to_owned())
            .collect::<Vec<_>>()
    };
    if names(piece) != names(first) {
        return Err(invalid(
            path,
            format!(
                "piece {k} carries the cell arrays {:?}, piece 0 {:?}: VTK needs the same arrays in every piece",
                names(piece),
                names(first)
            ),
        ));
    }
    Ok(())
}

fn write_values(w: &mut dyn Write, values: impl Iterator<Item = String>) -> std::io::Result<()> {
    // Nine values to a line keeps the files readable and diffable.
    for (i, v) in values.enumerate() {
        if i > 0 {
            w.write_all(if i % 9 == 0 { b"\n" } else { b" " })?;
        }
        w.write_all(v.as_bytes())?;
    }
    w.write_all(b"\n")
}

/// Writes `pieces` as one VTK XML PolyData document (ASCII, triangles as polygons) into `w`.
/// `path` only names the destination in errors.
///
/// # Errors
/// [`DataError::CannotWrite`] (naming `path`) for an empty piece list, a triangle naming a point
/// that does not exist, a cell array whose length is not the piece's triangle count, an array
/// name other than letters, digits and `_`, pieces with different array names, or a non-finite
/// value; [`DataError::Io`] when writing fails.
pub fn write_vtp_to(
    w: &mut dyn Write,
    path: &Path,
    pieces: &[SurfacePiece],
) -> Result<(), DataError> {
    let Some(first) = pieces.first() else {
        return Err(invalid(path, "a .vtp file needs at least one piece".into()));
    };
    for (k, piece) in pieces.iter().enumerate() {
        check_piece(path, k, piece, first)?;
    }
    let io = |source| DataError::Io {
        path: path.to_path_buf(),
        source,
    };
    (|| -> std::io::Result<()> {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
        )?;
        writeln!(w, "  <PolyData>")?;
        for piece in pieces {
            writeln!(
                w,
                r#"    <Piece NumberOfPoints="{}" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="{}">"#,
                piece.points.len(),
                piece.triangles.len()
            )?;
            writeln!(w, "      <Points>")?;
            writeln!(
                w,
                r#"        <DataArray type="Float64" NumberOfComponents="3" format="ascii">"#
            )?;
            write_values(w, piece.points.iter().flatten().map(|x| format!("{x:?}")))?;
            writeln!(w, "        </DataArray>")?;
            writeln!(w, "      </Points>")?;
            match piece.cell_data.first() {
                Some(a) => writeln!(w, r#"      <CellData Scalars="{}">"#, a.name)?,
                None => writeln!(w, "      <CellData>")?,
            }
            for a in &piece.cell_data {
                writeln!(
                    w,
                    r#"        <DataArray type="Float64" Name="{}" format="ascii">"#,
                    a.name
                )?;
                write_values(w, a.values.iter().map(|x| format!("{x:?}")))?;
                writeln!(w, "        </DataArray>")?;
            }
            writeln!(w, "      </CellData>")?;
            writeln!(w, "      <Polys>")?;
            writeln!(
                w,
                r#"        <DataArray type="Int64" Name="connectivity" format="ascii">"#
            )?;
            write_values(w, piece.triangles.iter().flatten().map(|i| i.to_string()))?;
            writeln!(w, "        </DataArray>")?;
            writeln!(w, r#"        <DataArray type="Int64" Name="offsets" format="ascii">"#)?;
            write_values(w, (1..=piece.triangles.len()).map(|t| (3 * t).to_string()))?;
            writeln!(w, "        </DataArray>")?;
            writeln!(w, "      </Polys>")?;
            writeln!(w, "    </Piece>")?;
        }
        writeln!(w, "  </PolyData>")?;
        writeln!(w, "</VTKFile>")
    })()
    .map_err(io)
}

/// Writes `pieces` to `path` as a VTK XML PolyData file (`.vtp`), atomically.
///
/// # Errors
/// As [`write_vtp_to`]; the output path must pass [`crate::check_output_path`].
pub fn write_vtp(path: &Path, pieces: &[SurfacePiece]) -> Result<(), DataError> {
    let mut buf = Vec::new();
    write_vtp_to(&mut buf, path, pieces)?;
    write_atomic(path, |w| w.write_all(&buf))
}

/// Writes a ParaView collection (`.pvd`) of `entries` to `path`, atomically: the time series
/// ParaView plays, one `.vtp` per step.
///
/// # Errors
/// [`DataError::CannotWrite`] for no entries, a non-finite time, entries out of order (times
/// increase; within one time, parts increase), or
/// a file name with a character that XML would need escaped (`<`, `>`, `&`, `"`);
/// [`DataError::Io`] when writing fails.
pub fn write_pvd(path: &Path, entries: &[PvdEntry]) -> Result<(), DataError> {
    if entries.is_empty() {
        return Err(invalid(
            path,
            "a .pvd collection needs at least one entry".into(),
        ));
    }
    for (i, e) in entries.iter().enumerate() {
        check_finite(path, "time of entry", i, e.time)?;
        if i > 0 {
            let before = &entries[i - 1];
            if e.time < before.time || (e.time == before.time && e.part <= before.part) {
                return Err(invalid(
                    path,
                    format!(
                        "entry {i}: time {} s, part {} does not follow time {} s, part {} (times increase; parts increase within a time)",
                        e.time, e.part, before.time, before.part
                    ),
                ));
            }
        }
        if e.file.is_empty() || e.file.contains(['<', '>', '&', '"']) {
            return Err(invalid(path, format!("entry {i}: file name {:?}", e.file)));
        }
    }
    let mut text = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for e in entries {
        text.push_str(&format!(
            "    <DataSet timestep=\"{}\" group=\"\" part=\"{}\" file=\"{}\"/>\n",
            e.time, e.part, e.file
        ));
    }
    text.push_str("  </Collection>\n</VTKFile>\n");
    write_atomic(path, |w| w.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> ([[f64; 3]; 4], [[u32; 3]; 2]) {
        (
            [
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            [[0, 1, 2], [0, 2, 3]],
        )
    }

    #[test]
    fn values_are_written_in_round_trip_form_and_offsets_count_corners() {
        let (points, triangles) = square();
        let p = [0.1 + 0.2, 1e-300];
        let piece = SurfacePiece {
            points: &points,
            triangles: &triangles,
            cell_data: vec![CellArray {
                name: "pressure_MPa",
                values: &p,
            }],
        };
        let mut buf = Vec::new();
        write_vtp_to(&mut buf, Path::new("m.vtp"), &[piece]).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert!(text.contains("0.30000000000000004 1e-300\n"), "{text}");
        assert!(text.contains(">\n0 1 2 0 2 3\n"), "{text}");
        assert!(text.contains(">\n3 6\n"), "{text}");
        assert!(text.contains(r#"NumberOfPoints="4""#) && text.contains(r#"NumberOfPolys="2""#));
    }

    #[test]
    fn bad_pieces_are_refused_with_the_reason() {
        let (points, triangles) = square();
        let one = [1.0];
        let two = [1.0, f64::NEG_INFINITY];
        let bad_index = [[0, 1, 7]];
        let cases: Vec<(Vec<SurfacePiece>, &str)> = vec![
            (vec![], "at least one piece"),
            (
                vec![SurfacePiece {
                    points: &points,
                    triangles: &bad_index,
                    cell_data: vec![],
                }],
                "names point 7 of 4",
            ),
            (
                vec![SurfacePiece {
                    points: &points,
                    triangles: &triangles,
                    cell_data: vec![CellArray {
                        name: "p",
                        values: &one,
                    }],
                }],
                "has 1 values for 2 triangles",
            ),
            (
                vec![SurfacePiece {
                    points: &points,
                    triangles: &triangles,
                    cell_data: vec![CellArray {
                        name: "depth_mm",
                        values: &two,
                    }],
                }],
                "non-finite",
            ),
            (
                vec![SurfacePiece {
                    points: &points,
                    triangles: &triangles,
                    cell_data: vec![CellArray {
                        name: "a b",
                        values: &[0.0, 0.0],
                    }],
                }],
                "letters, digits",
            ),
            (
                vec![
                    SurfacePiece {
                        points: &points,
                        triangles: &triangles,
                        cell_data: vec![],
                    },
                    SurfacePiece {
                        points: &points,
                        triangles: &triangles,
                        cell_data: vec![CellArray {
                            name: "p",
                            values: &[0.0, 0.0],
                        }],
                    },
                ],
                "the same arrays in every piece",
            ),
        ];
        for (pieces, expected) in cases {
            let e = write_vtp_to(&mut Vec::new(), Path::new("m.vtp"), &pieces).unwrap_err();
            assert!(e.to_string().contains(expected), "{e} lacks {expected:?}");
            assert!(e.to_string().contains("m.vtp"), "{e}");
        }
    }

    #[test]
    fn a_collection_lists_its_steps_in_time_order() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.pvd");
        let entry = |time, file, part| PvdEntry { time, file, part };
        write_pvd(
            &path,
            &[
                entry(0.0, "a.vtp", 0),
                entry(0.0, "a_femur.vtp", 1),
                entry(0.5, "b.vtp", 0),
            ],
        )
        .unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let at = |s: &str| text.find(s).unwrap();
        let a = at(r#"timestep="0" group="" part="0" file="a.vtp""#);
        let f = at(r#"timestep="0" group="" part="1" file="a_femur.vtp""#);
        let b = at(r#"timestep="0.5" group="" part="0" file="b.vtp""#);
        assert!(a < f && f < b);
        for bad in [
            vec![entry(0.5, "a.vtp", 0), entry(0.5, "b.vtp", 0)],
            vec![entry(0.5, "a.vtp", 0), entry(0.25, "b.vtp", 1)],
        ] {
            let e = write_pvd(&path, &bad).unwrap_err();
            assert!(e.to_string().contains("does not follow"), "{e}");
        }
        let e = write_pvd(&path, &[entry(f64::NAN, "a.vtp", 0)]).unwrap_err();
        assert!(e.to_string().contains("non-finite"), "{e}");
    }
}
