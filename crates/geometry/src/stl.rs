//! STL read (binary and ASCII) and write (binary), with an explicit length unit.
//!
//! The format is decided from the content, never from the file name: a file whose size is
//! exactly `84 + 50 n` bytes, `n` being the little-endian `u32` at byte 80, is binary (binary
//! files may start with `solid` too, so the size check comes first); otherwise a file that starts
//! with `solid` is parsed as ASCII. Anything else is a binary file with a wrong triangle count
//! or a truncated body, reported with the byte offset where it goes wrong.
//!
//! Real CAD exports are messy, so after reading, the triangles are cleaned:
//! vertices are welded ([`crate::weld::weld_points`], exact by default); degenerate triangles
//! ([`crate::mesh::is_degenerate`]) and duplicate triangles (the same three welded vertices as
//! an earlier triangle, in any order) are skipped and counted in the [`StlReport`]; triangles
//! with a non-finite coordinate are refused ([`GeometryError::NonFiniteTriangles`], with their
//! count and the first index) unless [`DefectPolicy::Skip`] skips them too; under
//! [`DefectPolicy::Refuse`] the first defective triangle in file order is refused with
//! [`GeometryError::StlDefect`]. Facet normals stored in the file are ignored: the normal follows
//! the winding, as everywhere in this crate; disagreements are counted.
//!
//! Reference: the STL format as documented by Burns, *Automated Fabrication* (1993), ch. 6
//! (80-byte header, `u32` count, 50-byte records of 12 `f32` and a `u16` attribute).

use std::io::Write;
use std::path::Path;

use nalgebra::{Point3, Vector3};

use crate::error::GeometryError;
use crate::mesh::{TriMesh, is_degenerate};
use crate::weld::weld_points;

/// The length unit of the coordinates in a file. Inside the code everything is millimetres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum LengthUnit {
    /// Metres (OpenSim geometry).
    Metre,
    /// Millimetres (CAD).
    Millimetre,
}

impl LengthUnit {
    /// Millimetres per unit (1000 for metres, 1 for millimetres).
    pub fn to_mm(self) -> f64 {
        match self {
            LengthUnit::Metre => 1000.0,
            LengthUnit::Millimetre => 1.0,
        }
    }

    /// Short name: `m` or `mm`.
    pub fn symbol(self) -> &'static str {
        match self {
            LengthUnit::Metre => "m",
            LengthUnit::Millimetre => "mm",
        }
    }
}

impl std::str::FromStr for LengthUnit {
    type Err = GeometryError;

    /// Parses `m` or `mm` (also `metre`, `meter`, `millimetre`, `millimeter`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "m" | "metre" | "meter" | "metres" | "meters" => Ok(LengthUnit::Metre),
            "mm" | "millimetre" | "millimeter" | "millimetres" | "millimeters" => {
                Ok(LengthUnit::Millimetre)
            }
            other => Err(GeometryError::param(
                "unit",
                format!("unknown length unit {other:?}; use m or mm"),
            )),
        }
    }
}

/// What to do with defective triangles (non-finite, degenerate, duplicate).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DefectPolicy {
    /// Skip degenerate and duplicate triangles and count them in the [`StlReport`]; refuse
    /// triangles with a non-finite coordinate with [`GeometryError::NonFiniteTriangles`]
    /// (dropping them would leave holes in a contact surface without a word).
    #[default]
    SkipRepairable,
    /// Skip every defective triangle, the non-finite ones too, and count them in the
    /// [`StlReport`] (for reporting what a file holds, as `arthro mesh stats` does).
    Skip,
    /// Fail with [`GeometryError::StlDefect`] at the first one.
    Refuse,
}

/// Options of [`read_stl`] and [`parse_stl`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StlOptions {
    /// The unit of the coordinates in the file.
    pub unit: LengthUnit,
    /// Vertices closer than this (mm, after unit conversion) are merged; 0 merges only equal
    /// coordinates (the usual case: STL repeats each shared vertex bit for bit).
    pub weld_tolerance_mm: f64,
    /// What to do with defective triangles.
    pub defects: DefectPolicy,
}

impl StlOptions {
    /// Exact welding, degenerate and duplicate triangles skipped, non-finite ones refused
    /// ([`DefectPolicy::SkipRepairable`]), coordinates in `unit`.
    pub fn new(unit: LengthUnit) -> Self {
        Self {
            unit,
            weld_tolerance_mm: 0.0,
            defects: DefectPolicy::SkipRepairable,
        }
    }
}

/// Which STL encoding a file used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum StlFormat {
    /// 80-byte header, `u32` count, 50-byte records.
    Binary,
    /// `solid ... facet normal ... outer loop ... vertex ... endsolid`.
    Ascii,
}

/// What [`parse_stl`] found and did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StlReport {
    /// Binary or ASCII.
    pub format: StlFormat,
    /// The binary header (lossy UTF-8, trailing spaces and NULs trimmed) or the ASCII solid name.
    pub header: String,
    /// Triangles in the file.
    pub triangles_in_file: usize,
    /// Triangles kept in the mesh.
    pub triangles_kept: usize,
    /// Triangles skipped because a coordinate was NaN or infinite.
    pub non_finite_skipped: usize,
    /// Triangles skipped as degenerate (zero area, or two corners welded together).
    pub degenerate_skipped: usize,
    /// Triangles skipped as duplicates of an earlier triangle.
    pub duplicate_skipped: usize,
    /// Corner references in the file (three per triangle kept) merged into existing vertices.
    pub corners_welded: usize,
    /// Kept triangles whose stored facet normal points against their winding (`n . n_w < 0`);
    /// zero stored normals are not counted. The winding wins; a large count means the file's
    /// normals or winding are unreliable.
    pub normals_disagreeing: usize,
}

impl StlReport {
    /// All skipped triangles.
    pub fn skipped(&self) -> usize {
        self.non_finite_skipped + self.degenerate_skipped + self.duplicate_skipped
    }
}

/// Reads an STL file (binary or ASCII, detected from the content). See the module docs.
pub fn read_stl(
    path: impl AsRef<Path>,
    options: &StlOptions,
) -> Result<(TriMesh, StlReport), GeometryError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| GeometryError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_stl(&bytes, options)
}

/// Parses STL bytes (binary or ASCII, detected from the content). See the module docs.
pub fn parse_stl(
    bytes: &[u8],
    options: &StlOptions,
) -> Result<(TriMesh, StlReport), GeometryError> {
    if !(options.weld_tolerance_mm >= 0.0 && options.weld_tolerance_mm.is_finite()) {
        return Err(GeometryError::param(
            "weld_tolerance_mm",
            format!("{} must be finite and >= 0", options.weld_tolerance_mm),
        ));
    }
    let starts_solid = {
        let s = bytes
            .iter()
            .position(|b| !b.is_ascii_whitespace())
            .unwrap_or(bytes.len());
        bytes[s..].len() >= 5 && bytes[s..s + 5].eq_ignore_ascii_case(b"solid")
    };
    if !binary_size_matches(bytes) && looks_like_utf16(bytes) {
        return Err(GeometryError::Stl {
            offset: 0,
            reason:
                "the file is utf-16 text, not stl: save it as ascii (utf-8) stl or as binary stl"
                    .into(),
        });
    }
    let raw = if binary_size_matches(bytes) {
        read_binary(bytes)?
    } else if starts_solid {
        match read_ascii(bytes) {
            Ok(raw) => raw,
            // A binary file whose header starts with `solid` but whose size is wrong: report
            // it as binary if it is not plain text.
            Err(e) if bytes.len() >= 84 && !looks_like_text(bytes) => {
                return Err(binary_size_error(bytes).unwrap_or(e));
            }
            Err(e) => return Err(e),
        }
    } else {
        return Err(
            binary_size_error(bytes).unwrap_or_else(|| GeometryError::Stl {
                offset: 0,
                reason: "neither a binary nor an ascii stl".into(),
            }),
        );
    };
    clean(raw, options)
}

/// Smallest and largest plausible extent of a knee component (mm): the largest side of the
/// bounding box of a femoral component, insert or inlay lies well inside 5 mm - 0.5 m, while a
/// millimetre mesh read as metres is a thousand times too large and the reverse a thousand
/// times too small.
pub const KNEE_EXTENT_RANGE_MM: (f64, f64) = (5.0, 500.0);

/// The largest bounding-box extent of `mesh` (mm), checked against [`KNEE_EXTENT_RANGE_MM`]
/// for a mesh read in `unit`.
///
/// # Errors
/// [`GeometryError::ImplausibleSize`] outside the range (or for a mesh without vertices).
pub fn check_knee_size(mesh: &TriMesh, unit: LengthUnit) -> Result<f64, GeometryError> {
    let extent = mesh.bounding_box().map_or(0.0, |(lo, hi)| (hi - lo).amax());
    let (min_mm, max_mm) = KNEE_EXTENT_RANGE_MM;
    if (min_mm..=max_mm).contains(&extent) {
        Ok(extent)
    } else {
        Err(GeometryError::ImplausibleSize {
            extent_mm: extent,
            unit: unit.symbol(),
            min_mm,
            max_mm,
        })
    }
}

/// Writes `mesh` as binary STL to any writer, coordinates in `unit`. The header names the unit
/// (`arthro-geometry binary stl, unit mm`) and never starts with `solid`; facet normals are the
/// winding normals (zero for zero-area triangles); attributes are 0.
///
/// To write a file, give it a writer that replaces the file only once it is whole, such as
/// arthro-data's `write_atomic` (`write_atomic(path, |w| write_stl_to(w, &mesh, unit))`): this
/// crate writes no files of its own, so the rules for an output path live in one place.
///
/// # Errors
/// The writer's errors, and [`std::io::ErrorKind::InvalidInput`] for a mesh of more triangles
/// than binary STL counts (2^32 - 1).
pub fn write_stl_to<W: Write + ?Sized>(
    w: &mut W,
    mesh: &TriMesh,
    unit: LengthUnit,
) -> std::io::Result<()> {
    let count = u32::try_from(mesh.len()).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} triangles exceed the binary stl limit", mesh.len()),
        )
    })?;
    let mut header = [b' '; 80];
    let text = format!("arthro-geometry binary stl, unit {}", unit.symbol());
    header[..text.len()].copy_from_slice(text.as_bytes());
    w.write_all(&header)?;
    w.write_all(&count.to_le_bytes())?;
    let scale = 1.0 / unit.to_mm();
    let mut rec = [0u8; 50];
    for t in 0..mesh.len() {
        let n = mesh.normal(t).unwrap_or_else(Vector3::zeros);
        let mut put = |k: usize, v: f64| {
            rec[4 * k..4 * k + 4].copy_from_slice(&(v as f32).to_le_bytes());
        };
        for (k, c) in n.iter().enumerate() {
            put(k, *c);
        }
        for (i, p) in mesh.corners(t).iter().enumerate() {
            for (k, c) in p.coords.iter().enumerate() {
                put(3 + 3 * i + k, c * scale);
            }
        }
        w.write_all(&rec)?;
    }
    Ok(())
}

/// Triangles as read, before cleaning: corners in file units, stored normal.
struct Raw {
    format: StlFormat,
    header: String,
    triangles: Vec<([[f64; 3]; 3], [f64; 3])>,
}

fn binary_size_matches(bytes: &[u8]) -> bool {
    bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        84 + 50 * n == bytes.len() as u64
    }
}

/// The error for a binary file whose size does not match its count, or `None` if it matches.
fn binary_size_error(bytes: &[u8]) -> Option<GeometryError> {
    let len = bytes.len() as u64;
    if len < 84 {
        return Some(GeometryError::Stl {
            offset: bytes.len(),
            reason: format!(
                "file of {len} bytes ends inside the 84-byte binary header and is not ascii stl"
            ),
        });
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    let expected = 84 + 50 * n;
    if expected == len {
        return None;
    }
    let complete = (len - 84) / 50;
    Some(if len < expected {
        GeometryError::Stl {
            offset: (84 + 50 * complete) as usize,
            reason: format!(
                "truncated binary stl: the header announces {n} triangles ({expected} bytes) \
                 but the file has {len} bytes; triangle {complete} is incomplete"
            ),
        }
    } else {
        GeometryError::Stl {
            offset: expected as usize,
            reason: format!(
                "wrong triangle count: the header announces {n} triangles ({expected} bytes) \
                 but {} more bytes follow (room for {complete} triangles)",
                len - expected
            ),
        }
    })
}

/// A UTF-16 byte-order mark, or `solid` spelled with a zero byte beside every letter.
fn looks_like_utf16(bytes: &[u8]) -> bool {
    let body = match bytes {
        [0xFF, 0xFE, rest @ ..] | [0xFE, 0xFF, rest @ ..] => return rest.len() % 2 == 0,
        _ => bytes,
    };
    body.len() >= 10
        && (body[..10].eq_ignore_ascii_case(b"s\0o\0l\0i\0d\0")
            || body[..10].eq_ignore_ascii_case(b"\0s\0o\0l\0i\0d"))
}

fn looks_like_text(bytes: &[u8]) -> bool {
    bytes
        .iter()
        .all(|&b| b.is_ascii_graphic() || b.is_ascii_whitespace())
}

fn read_binary(bytes: &[u8]) -> Result<Raw, GeometryError> {
    let header = String::from_utf8_lossy(&bytes[..80])
        .trim_end_matches(['\0', ' '])
        .to_string();
    let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let triangles = bytes[84..]
        .chunks_exact(50)
        .enumerate()
        .map(|(t, _)| {
            let o = 84 + 50 * t;
            let v = |k: usize| f(o + 4 * k) as f64;
            let normal = [v(0), v(1), v(2)];
            let c = |i: usize| [v(3 + 3 * i), v(4 + 3 * i), v(5 + 3 * i)];
            ([c(0), c(1), c(2)], normal)
        })
        .collect();
    Ok(Raw {
        format: StlFormat::Binary,
        header,
        triangles,
    })
}

fn read_ascii(bytes: &[u8]) -> Result<Raw, GeometryError> {
    let text = std::str::from_utf8(bytes).map_err(|e| GeometryError::Stl {
        offset: e.valid_up_to(),
        reason: "ascii stl is not valid utf-8 here".into(),
    })?;
    let mut lines = AsciiLines::new(text);
    let mut header = None;
    let mut triangles = Vec::new();
    while let Some((first, rest)) = lines.next_keyword()? {
        if !first.eq_ignore_ascii_case("solid") {
            return Err(lines.error(format!("expected `solid`, found `{first}`")));
        }
        if header.is_none() {
            header = Some(rest.trim().to_string());
        }
        loop {
            let (kw, rest) = lines
                .next_keyword()?
                .ok_or_else(|| lines.error("file ends before `endsolid`".into()))?;
            if kw.eq_ignore_ascii_case("endsolid") {
                break;
            }
            if !kw.eq_ignore_ascii_case("facet") {
                return Err(lines.error(format!("expected `facet` or `endsolid`, found `{kw}`")));
            }
            let normal = match rest.split_whitespace().collect::<Vec<_>>().as_slice() {
                [kw, x, y, z] if kw.eq_ignore_ascii_case("normal") => {
                    [lines.num(x)?, lines.num(y)?, lines.num(z)?]
                }
                _ => return Err(lines.error("expected `facet normal nx ny nz`".into())),
            };
            lines.expect("outer", Some("loop"))?;
            let mut corners = [[0.0; 3]; 3];
            for c in &mut corners {
                let rest = lines.expect("vertex", None)?;
                match rest.split_whitespace().collect::<Vec<_>>().as_slice() {
                    [x, y, z] => *c = [lines.num(x)?, lines.num(y)?, lines.num(z)?],
                    _ => return Err(lines.error("expected `vertex x y z`".into())),
                }
            }
            lines.expect("endloop", None)?;
            lines.expect("endfacet", None)?;
            triangles.push((corners, normal));
        }
    }
    Ok(Raw {
        format: StlFormat::Ascii,
        header: header.ok_or_else(|| lines.error("no `solid` found".into()))?,
        triangles,
    })
}

/// Line-by-line reader of ASCII STL that remembers where it is for error messages.
struct AsciiLines<'a> {
    text: &'a str,
    pos: usize,
    line_start: usize,
    line: usize,
}

impl<'a> AsciiLines<'a> {
    fn new(text: &'a str) -> Self {
        Self {
            text,
            pos: 0,
            line_start: 0,
            line: 0,
        }
    }

    /// The next non-empty line as (first word, rest), or `None` at the end.
    fn next_keyword(&mut self) -> Result<Option<(&'a str, &'a str)>, GeometryError> {
        while self.pos < self.text.len() {
            let start = self.pos;
            let end = self.text[start..]
                .find('\n')
                .map_or(self.text.len(), |i| start + i);
            self.pos = (end + 1).min(self.text.len()).max(end);
            self.line += 1;
            self.line_start = start;
            let l = self.text[start..end].trim();
            if l.is_empty() {
                continue;
            }
            let (first, rest) = l.split_once(char::is_whitespace).unwrap_or((l, ""));
            return Ok(Some((first, rest)));
        }
        Ok(None)
    }

    /// Expects a line starting with `kw` (and optionally `second`); returns the rest.
    fn expect(&mut self, kw: &str, second: Option<&str>) -> Result<&'a str, GeometryError> {
        let want = match second {
            Some(s) => format!("{kw} {s}"),
            None => kw.to_string(),
        };
        let (first, rest) = self
            .next_keyword()?
            .ok_or_else(|| self.error(format!("file ends where `{want}` was expected")))?;
        let ok = first.eq_ignore_ascii_case(kw)
            && second.is_none_or(|s| rest.trim().eq_ignore_ascii_case(s));
        if ok {
            Ok(rest)
        } else {
            Err(self.error(format!(
                "expected `{want}`, found `{first} {}`",
                rest.trim()
            )))
        }
    }

    fn num(&self, s: &str) -> Result<f64, GeometryError> {
        s.parse::<f64>()
            .map_err(|_| self.error(format!("`{s}` is not a number")))
    }

    fn error(&self, what: String) -> GeometryError {
        GeometryError::Stl {
            offset: self.line_start,
            reason: format!("line {}: {what}", self.line.max(1)),
        }
    }
}

/// Why a triangle is skipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Defect {
    NonFinite,
    Degenerate,
    Duplicate,
}

impl Defect {
    fn kind(self) -> &'static str {
        match self {
            Defect::NonFinite => "non-finite",
            Defect::Degenerate => "degenerate",
            Defect::Duplicate => "a duplicate",
        }
    }
}

fn clean(raw: Raw, options: &StlOptions) -> Result<(TriMesh, StlReport), GeometryError> {
    let scale = options.unit.to_mm();
    let n = raw.triangles.len();
    let mut defect: Vec<Option<Defect>> = vec![None; n];
    // Corners of the finite triangles, in file order.
    let mut finite = Vec::with_capacity(n);
    let mut points = Vec::with_capacity(3 * n);
    for (index, (corners, _)) in raw.triangles.iter().enumerate() {
        if corners.iter().flatten().all(|c| c.is_finite()) {
            finite.push(index);
            points.extend(
                corners
                    .iter()
                    .map(|c| Point3::new(c[0] * scale, c[1] * scale, c[2] * scale)),
            );
        } else {
            defect[index] = Some(Defect::NonFinite);
        }
    }
    let (welded, map) = weld_points(&points, options.weld_tolerance_mm)?;
    let mut indexed: Vec<(usize, [u32; 3])> = Vec::with_capacity(finite.len());
    // (sorted vertex triple, file index) of the non-degenerate triangles, for duplicates.
    let mut keys: Vec<([u32; 3], usize)> = Vec::with_capacity(finite.len());
    for (k, &index) in finite.iter().enumerate() {
        let t = [map[3 * k], map[3 * k + 1], map[3 * k + 2]];
        let corners = t.map(|i| welded[i as usize]);
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || is_degenerate(&corners) {
            defect[index] = Some(Defect::Degenerate);
            continue;
        }
        let mut key = t;
        key.sort_unstable();
        keys.push((key, index));
        indexed.push((index, t));
    }
    // Sorting groups equal triples; within a group the earliest in the file is kept.
    keys.sort_unstable();
    for w in keys.windows(2) {
        if w[0].0 == w[1].0 {
            defect[w[1].1] = Some(Defect::Duplicate);
        }
    }
    let non_finite = defect
        .iter()
        .filter(|&&d| d == Some(Defect::NonFinite))
        .count();
    if options.defects == DefectPolicy::SkipRepairable
        && let Some(first) = defect.iter().position(|&d| d == Some(Defect::NonFinite))
    {
        return Err(GeometryError::NonFiniteTriangles {
            count: non_finite,
            first,
            triangles: n,
        });
    }
    if options.defects == DefectPolicy::Refuse
        && let Some((index, d)) = defect
            .iter()
            .enumerate()
            .find_map(|(i, d)| d.map(|d| (i, d)))
    {
        return Err(GeometryError::StlDefect {
            index,
            kind: d.kind(),
        });
    }
    let count = |d: Defect| defect.iter().filter(|&&x| x == Some(d)).count();
    let mut report = StlReport {
        format: raw.format,
        header: raw.header,
        triangles_in_file: n,
        triangles_kept: 0,
        non_finite_skipped: count(Defect::NonFinite),
        degenerate_skipped: count(Defect::Degenerate),
        duplicate_skipped: count(Defect::Duplicate),
        corners_welded: 0,
        normals_disagreeing: 0,
    };
    let mut triangles = Vec::with_capacity(indexed.len());
    for (index, t) in indexed {
        if defect[index].is_some() {
            continue;
        }
        let [a, b, c] = t.map(|i| welded[i as usize]);
        let stored = Vector3::from(raw.triangles[index].1);
        if (b - a).cross(&(c - a)).dot(&stored) < 0.0 {
            report.normals_disagreeing += 1;
        }
        triangles.push(t);
    }
    report.triangles_kept = triangles.len();
    // Drop vertices only referenced by skipped triangles, keeping first-use order.
    let mut remap = vec![u32::MAX; welded.len()];
    let mut vertices = Vec::with_capacity(welded.len());
    for t in &mut triangles {
        for i in t.iter_mut() {
            if remap[*i as usize] == u32::MAX {
                remap[*i as usize] = vertices.len() as u32;
                vertices.push(welded[*i as usize]);
            }
            *i = remap[*i as usize];
        }
    }
    report.corners_welded = 3 * triangles.len() - vertices.len();
    Ok((TriMesh::new(vertices, triangles)?, report))
}

#[cfg(test)]
#[path = "stl_tests.rs"]
mod tests;
