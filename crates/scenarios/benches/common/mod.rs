//! Problems shared by the benches and examples.

pub mod trial;
