//! One module per subcommand; each only wires library crates together.

pub mod comak;
pub mod comak_figure;
pub mod contact;
pub mod filter;
pub mod input;
pub mod ligament;
pub mod mesh;
pub mod model;
pub mod model_tka;
pub mod passive_flexion;
pub mod pressure_map;
pub mod psd;
pub mod simulate;
