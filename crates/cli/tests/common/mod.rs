//! Helpers shared by the CLI's test binaries.

#![allow(dead_code)]

pub mod sto;
pub mod vtp;
