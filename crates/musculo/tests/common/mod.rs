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
    data_dir(
        "data/lenhart2015",
        "../../../shared/data/models/lenhart2015",
        "lenhart2015.osim",
    )
}

/// The first of the project copy `project` and the shared copy `shared` (both relative to this
/// crate) that holds `marker`; `None` (after printing why) when neither does, outside CI.
///
/// # Panics
/// When neither holds it and the environment variable `CI` is `true`.
fn data_dir(project: &str, shared: &str, marker: &str) -> Option<PathBuf> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let candidates = [manifest.join(project), manifest.join(shared)];
    for dir in &candidates {
        if dir.join(marker).exists() {
            return Some(dir.clone());
        }
    }
    let msg = format!(
        "{marker} is in neither {} nor {}",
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
    data_dir(
        "data/cams-innex",
        "../../../shared/data/implants/cams-innex",
        "cams_Mplus_right_contact.osim",
    )
}
