//! # arthro-geometry
//!
//! Everything that places and describes surfaces in a knee model: Grood-Suntay joint coordinates
//! and the rigid pose of the femoral component relative to the tibial component (with the
//! analytic pose Jacobian and left/right mirroring), indexed triangle meshes (welding, boundary
//! edges, orientation, statistics), STL input and output with an explicit length unit,
//! closed-form test surfaces, and a parametric total-knee implant generator. Lengths are
//! millimetres and angles radians inside the code.
//!
//! | module | what it holds |
//! |---|---|
//! | [`joint`] | [`JointCoordinates`], [`Pose`], [`JointJacobian`]: the Grood-Suntay JCS |
//! | [`mirror`] | right/left reflection of poses, coordinates, vectors and meshes |
//! | [`mesh`], [`topology`], [`weld`], [`stats`] | [`TriMesh`] and what can be asked of it |
//! | [`stl`] | [`read_stl`], [`write_stl_to`] (any writer), the [`StlReport`] of what was skipped |
//! | [`primitives`] | plane patch, sphere cap, cylinder patch at a target element size |
//! | [`implant`] | [`Implant`]: femoral condyles and insert dishes from [`ImplantParams`]; the dome [`PatellarButton`] |
//!
//! ```
//! use arthro_geometry::{Dof, JointCoordinates};
//!
//! // 30 deg of flexion, femoral origin 20 mm above the tibial origin.
//! let q = JointCoordinates::from_degrees_mm(30.0, 0.0, 0.0, 0.0, 0.0, 20.0);
//! let pose = q.to_pose();
//! let back = JointCoordinates::from_pose(&pose).unwrap();
//! assert!((back.get(Dof::Fe) - 30f64.to_radians()).abs() < 1e-12);
//! assert!((pose.translation.vector.z - 20.0).abs() < 1e-12);
//! ```
//!
//! An implant, placed at its nominal contact height, written to STL and read back:
//!
//! ```
//! use arthro_geometry::{Implant, LengthUnit, MeshStats, ImplantPreset, StlOptions};
//! use arthro_geometry::stl::{parse_stl, write_stl_to};
//!
//! let implant = Implant::preset(ImplantPreset::UltraCongruent)?;
//! let pose = implant.nominal_coordinates().to_pose();
//! let femur = implant.femur().transformed(&pose);
//! let (lo, _) = femur.bounding_box().unwrap();
//! assert!(lo.z.abs() < 1e-9); // the condyles touch the dish lowest points (z = 0)
//!
//! let mut bytes = Vec::new();
//! write_stl_to(&mut bytes, implant.insert(), LengthUnit::Millimetre)?;
//! let (insert, report) = parse_stl(&bytes, &StlOptions::new(LengthUnit::Millimetre))?;
//! assert_eq!((insert.len(), report.skipped()), (implant.insert().len(), 0));
//! let stats = MeshStats::of(&insert, report.degenerate_skipped)?;
//! assert!(stats.boundary_edges > 0); // an open contact surface
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod error;
pub mod implant;
pub mod joint;
pub mod mesh;
pub mod mirror;
pub mod primitives;
pub mod stats;
pub mod stl;
pub mod topology;
pub mod weld;
pub mod wrench;

pub use error::GeometryError;
pub use implant::{
    Compartment, Implant, ImplantParams, ImplantPreset, PatellarButton, PatellarButtonParams,
};
pub use joint::{Dof, JointCoordinates, JointJacobian, Pose, ToPose};
pub use mesh::TriMesh;
pub use mirror::{mirror_axial, mirror_point, mirror_pose, mirror_vector};
pub use primitives::{CapSize, CylinderPatch, Facing, PlanePatch, SphereCap};
pub use stats::MeshStats;
pub use stl::{
    DefectPolicy, KNEE_EXTENT_RANGE_MM, LengthUnit, StlFormat, StlOptions, StlReport,
    check_knee_size, read_stl, write_stl_to,
};
pub use wrench::{JacobianDerivative, Wrench};

/// Compiles (and, where it needs no files, runs) the README's example as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
