//! Records the optimisation level cargo compiles this crate at (`OPT_LEVEL`, which a build
//! script sees for the profile being built), so that the study binary can say at start when it
//! runs unoptimised. `debug_assertions` cannot tell: the workspace's dev profile keeps them on
//! while optimising.
fn main() {
    let level = std::env::var("OPT_LEVEL").unwrap_or_else(|_| "unknown".to_owned());
    println!("cargo:rustc-env=REPRODUCTIONS_OPT_LEVEL={level}");
    println!("cargo:rerun-if-changed=build.rs");
}
