//! # arthro
//!
//! Joint-level knee contact mechanics for researchers and implant engineers: one dependency that
//! re-exports the arthro crates under short names.
//!
//! | module | crate | what it holds |
//! |---|---|---|
//! | [`signal`] | `arthro-signal` | Butterworth filters, zero-phase filtering, Welch PSD |
//! | [`metrics`] | `arthro-metrics` | RMSE, maximum error, percent change, Spearman |
//! | [`geometry`] | `arthro-geometry` | joint coordinates, poses, triangle meshes, implants |
//! | [`data`] | `arthro-data` | the trial model and its file formats |
//! | [`contact`] | `arthro-contact` | elastic-foundation contact |
//! | [`scenarios`] | `arthro-scenarios` | the joint model, the trial driver ([`scenarios::simulate_trial`]), per-DOF control, springs, ligaments, the solver |
//! | [`musculo`] | `arthro-musculo` | OpenSim models: the `.osim` reader, kinematics, muscle and ligament paths, inverse dynamics, cartilage contact (SI units) |
//! | [`plot`] | `arthro-plot` | SVG figures of results: contact pressure maps with their colour bar, time series on stacked panels |
//! | [`nalgebra`] | `nalgebra` 0.35 | the linear algebra of every public type (`Vector3<f64>`, `Isometry3<f64>`, ...) |
//!
//! Every module is the named crate re-exported whole, so this one page is the manual: each
//! module's page is its crate's documentation, with its examples written against the crate's own
//! name (`arthro_contact::...` is `arthro::contact::...`). [`nalgebra`] is the version the
//! crates are built with (0.35): use `arthro::nalgebra` rather than a direct dependency, so that
//! the vector and isometry types always match.
//!
//! ## The whole path
//!
//! A parametric implant preset, its elastic-foundation contact model, a load-controlled
//! scenario, a short trial and one metric. Units inside are mm, N, N*mm and radians; a trial's
//! channels are in degrees, mm, N and N*m (`docs/conventions.md`).
//!
//! ```
//! use arthro::contact::{ContactModel, FreglyLaw};
//! use arthro::data::{CanonicalChannel, Trial};
//! use arthro::geometry::{Implant, ImplantParams};
//! use arthro::scenarios::{DriverOptions, JointModel, ScenarioPreset, Series, simulate_trial};
//!
//! // 1. The ultra-congruent preset, meshed coarsely (2 mm elements) for a quick run.
//! let implant = Implant::build(ImplantParams::ultra_congruent().with_element_size(2.0))?;
//! // 2. Its contact: insert layer, femoral surface and the Fregly et al. (2008) law.
//! let contact = ContactModel::from_implant(&implant, FreglyLaw::default())?;
//! let model = JointModel::new(contact);
//! // 3. A short trial: 1000 N of compression while the knee flexes 0 -> 20 deg.
//! let time_s = vec![0.0, 0.05, 0.1, 0.15, 0.2];
//! let mut trial = Trial::new(time_s.clone())?;
//! for c in CanonicalChannel::ALL {
//!     let values = match c {
//!         CanonicalChannel::Fe => time_s.iter().map(|t| 100.0 * t).collect(),
//!         CanonicalChannel::Si => vec![37.2; 5], // where the solve starts: just above contact
//!         CanonicalChannel::ForceSi => vec![-1000.0; 5],
//!         _ => vec![0.0; 5],
//!     };
//!     trial = trial.with_canonical(c, values)?;
//! }
//! // 4. The LDCS paper's load control: flexion prescribed, the other five DOFs under the loads.
//! let sim = simulate_trial(&model, &trial, &ScenarioPreset::Lc, &DriverOptions::default())?
//!     .require_all_converged()?;
//! // 5. One metric: the contact force against the applied load (RMSE, N).
//! let applied = vec![1000.0; 5];
//! let error = arthro::metrics::rmse(sim.series(Series::ForceAxial), &applied)?;
//! assert!(error < 1e-2, "{error} N");
//! // The output is a canonical trial for files: sim.output.write_csv_atomic("out.csv").
//! assert_eq!(sim.series(Series::CopAp).len(), 5);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

#[doc(inline)]
pub use arthro_contact as contact;
#[doc(inline)]
pub use arthro_data as data;
#[doc(inline)]
pub use arthro_geometry as geometry;
#[doc(inline)]
pub use arthro_metrics as metrics;
#[doc(inline)]
pub use arthro_musculo as musculo;
#[doc(inline)]
pub use arthro_plot as plot;
#[doc(inline)]
pub use arthro_scenarios as scenarios;
#[doc(inline)]
pub use arthro_signal as signal;
/// nalgebra 0.35, the linear algebra of arthro's public types (`Vector3<f64>`, `Point3<f64>`,
/// `Isometry3<f64>`, ...): the same crate as `arthro::contact::nalgebra`. This manual carries
/// its pages here, once.
pub use nalgebra;
