//! # arthro-musculo
//!
//! OpenSim musculoskeletal models for knee studies. This layer works in SI units as OpenSim
//! does (metres, radians, newtons). It currently holds [`wrap`]: the path-wrapping geometry of
//! OpenSim 4.6 (`WrapCylinder`, `WrapEllipsoid`, `WrapSphere`), checked against OpenSim itself.
//!
//! ```
//! use arthro_musculo::wrap::{CylinderTangency, Quadrant, WrapCylinder, WrapResult};
//! use nalgebra::Vector3;
//!
//! // A line passing straight through a 2 cm cylinder wraps around it.
//! let cylinder = WrapCylinder::new(0.02, 0.2).unwrap();
//! let p1 = Vector3::new(-0.1, 0.005, 0.0);
//! let p2 = Vector3::new(0.1, 0.005, 0.0);
//! match cylinder.wrap_line(&p1, &p2, Quadrant::All, CylinderTangency::SingleWrap) {
//!     WrapResult::Wrapped(w) => assert!(w.total_length(&p1, &p2) > 0.2),
//!     other => panic!("expected a wrap, got {other:?}"),
//! }
//! ```

#![forbid(unsafe_code)]

pub mod wrap;
