//! Problems shared by the benches and examples.

pub mod slab_cap;
