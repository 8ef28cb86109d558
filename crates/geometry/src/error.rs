//! The error type of arthro-geometry.

/// Everything that can go wrong in arthro-geometry.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// The femoral medio-lateral axis is parallel to the tibial long axis (|aa| = 90 deg):
    /// the Grood-Suntay coordinates are undefined there. Check the pose's rotation.
    #[error("joint coordinates are undefined: femoral ML axis parallel to tibial long axis")]
    GimbalLock,
    /// A mesh was built from invalid data (a vertex index out of range, a non-finite vertex).
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// A geometric parameter is out of its valid range (a non-positive radius or element size,
    /// a zero-length direction, a mesh that would be unreasonably large). The message names the
    /// parameter and its value; pass a finite value in the stated range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter's name as in the API (for example `element_size`).
        name: &'static str,
        /// What is wrong with it, including the value given.
        reason: String,
    },
    /// A file could not be read or written. Check the path and permissions.
    #[error("cannot access {path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// An STL file is malformed: truncated, a wrong triangle count, or an ASCII syntax error.
    /// `offset` is the byte where reading went wrong (for ASCII, the start of the line named in
    /// `reason`). Re-export the file from the CAD tool; a truncated file was cut while copying.
    #[error("malformed stl at byte {offset}: {reason}")]
    Stl {
        /// Byte offset into the file.
        offset: usize,
        /// What was wrong.
        reason: String,
    },
    /// An STL triangle is defective and the options said to refuse defects
    /// ([`crate::stl::DefectPolicy::Refuse`]). Use [`crate::stl::DefectPolicy::Skip`] to skip
    /// and count such triangles instead.
    #[error("stl triangle {index} (0-based, in file order) is {kind}")]
    StlDefect {
        /// Index of the triangle in the file.
        index: usize,
        /// `non-finite`, `degenerate` or `a duplicate`.
        kind: &'static str,
    },
    /// An STL file holds triangles with a NaN or infinite coordinate. They are refused by
    /// default ([`crate::DefectPolicy::SkipRepairable`]): skipping them would leave holes in the
    /// surface. Re-export the file, or read it with [`crate::DefectPolicy::Skip`] to see what
    /// else it holds.
    #[error(
        "{count} of {triangles} stl triangles have a non-finite (NaN or infinite) coordinate, the first is triangle {first} (0-based, in file order)"
    )]
    NonFiniteTriangles {
        /// Number of such triangles.
        count: usize,
        /// Index of the first in the file.
        first: usize,
        /// Triangles in the file.
        triangles: usize,
    },
    /// A mesh's size is implausible for the length unit it was declared in (a millimetre mesh
    /// read as metres, or the reverse): its largest bounding-box extent lies outside the range
    /// of a knee component. Check the unit.
    #[error(
        "the mesh is {extent_mm} mm across (largest bounding-box extent, read in {unit}), outside the {min_mm}-{max_mm} mm of a knee component: is the unit right?"
    )]
    ImplausibleSize {
        /// The largest bounding-box extent (mm, after unit conversion).
        extent_mm: f64,
        /// The unit the coordinates were read in (`m` or `mm`).
        unit: &'static str,
        /// Smallest plausible extent (mm).
        min_mm: f64,
        /// Largest plausible extent (mm).
        max_mm: f64,
    },
}

impl GeometryError {
    /// Shorthand for [`GeometryError::InvalidParameter`].
    pub(crate) fn param(name: &'static str, reason: impl Into<String>) -> Self {
        Self::InvalidParameter {
            name,
            reason: reason.into(),
        }
    }
}
