//! Helpers shared by the CLI's test binaries.

#![allow(dead_code)]

pub mod vtp;
