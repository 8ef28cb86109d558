//! Where the tests find lenhart2015: the project copy in `data/lenhart2015/` first, then the
//! shared data set beside the repository (`../shared/data/models/lenhart2015/`). When neither
//! is present a test skips with a printed reason, except under `CI=true`, where it fails.

#![allow(dead_code)]

use std::path::PathBuf;

/// The folder holding `lenhart2015.osim`, or `None` (after printing why) when it is absent
/// outside CI.
///
/// # Panics
/// When the model is absent and the environment variable `CI` is `true`.
pub fn lenhart_dir() -> Option<PathBuf> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let candidates = [
        manifest.join("data/lenhart2015"),
        manifest.join("../../../shared/data/models/lenhart2015"),
    ];
    for dir in &candidates {
        if dir.join("lenhart2015.osim").exists() {
            return Some(dir.clone());
        }
    }
    let msg = format!(
        "lenhart2015.osim is in neither {} nor {}",
        candidates[0].display(),
        candidates[1].display()
    );
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("{msg} (CI=true: a missing data set fails the test)");
    }
    println!("skipped: {msg}");
    None
}

/// The path of `lenhart2015.osim` (see [`lenhart_dir`]).
pub fn lenhart_osim() -> Option<PathBuf> {
    lenhart_dir().map(|d| d.join("lenhart2015.osim"))
}

/// The folder holding the CAMS-Knee Innex contact model (`cams_Mplus_right_contact.osim` and
/// its two contact meshes): the project copy in `data/cams-innex/` first, then the shared data
/// set (`../shared/data/implants/cams-innex/`); `None` (after printing why) when absent outside
/// CI.
///
/// # Panics
/// When the files are absent and the environment variable `CI` is `true`.
pub fn cams_dir() -> Option<PathBuf> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let candidates = [
        manifest.join("data/cams-innex"),
        manifest.join("../../../shared/data/implants/cams-innex"),
    ];
    for dir in &candidates {
        if dir.join("cams_Mplus_right_contact.osim").exists() {
            return Some(dir.clone());
        }
    }
    let msg = format!(
        "cams_Mplus_right_contact.osim is in neither {} nor {}",
        candidates[0].display(),
        candidates[1].display()
    );
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("{msg} (CI=true: a missing data set fails the test)");
    }
    println!("skipped: {msg}");
    None
}
