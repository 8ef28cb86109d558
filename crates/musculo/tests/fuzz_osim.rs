//! Property-based fuzzing of the `.osim` reader: random bytes, byte-mutated models and models
//! with their elements' text swapped for hostile values never panic; whatever the reader
//! accepts poses at its default coordinates without a panic.
//!
//! CI runs proptest's default 256 cases per property; the documented long run is
//! `PROPTEST_CASES=100000 cargo test --release -p arthro-musculo --test fuzz_osim`
//! (docs/conventions.md, "Input rules"). The lenhart2015 property reads an 860 kB model per
//! case (tens of ms), so it runs a tenth of the cases, at most 256, whatever `PROPTEST_CASES`
//! says (with `PROPTEST_CASES=100000` an uncapped run had not finished after 5 minutes).

use std::path::Path;

use arthro_musculo::{Kinematics, parse_model};
use arthro_test_support::{capped_config, edits, mutate, run_property};
use proptest::prelude::*;

/// A small model with a pin joint, a body, a muscle path and a ligament: every section the
/// reader dispatches on, so that mutations reach each of them.
const SMALL: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000"><Model name="arm">
  <gravity>0 -9.80665 0</gravity>
  <BodySet><objects>
    <Body name="forearm"><mass>1</mass><mass_center>0 -0.2 0</mass_center>
      <inertia>0.01 0.001 0.01 0 0 0</inertia>
      <WrapObjectSet><objects>
        <WrapCylinder name="cyl"><xyz_body_rotation>0 0 0</xyz_body_rotation>
          <translation>0 0 0</translation><radius>0.02</radius><length>0.1</length>
          <quadrant>+x</quadrant></WrapCylinder>
      </objects></WrapObjectSet></Body>
  </objects></BodySet>
  <JointSet><objects>
    <PinJoint name="elbow">
      <socket_parent_frame>/ground</socket_parent_frame>
      <socket_child_frame>/bodyset/forearm</socket_child_frame>
      <coordinates><Coordinate name="flex"><default_value>0.3</default_value>
        <range>0 2.5</range></Coordinate></coordinates>
    </PinJoint>
  </objects></JointSet>
  <ForceSet><objects>
    <Millard2012EquilibriumMuscle name="m">
      <GeometryPath name="path"><PathPointSet><objects>
        <PathPoint name="p1"><socket_parent_frame>/ground</socket_parent_frame>
          <location>0.05 0.1 0</location></PathPoint>
        <PathPoint name="p2"><socket_parent_frame>/bodyset/forearm</socket_parent_frame>
          <location>0.03 -0.1 0</location></PathPoint>
      </objects></PathPointSet>
      <PathWrapSet><objects><PathWrap name="w"><wrap_object>cyl</wrap_object></PathWrap>
      </objects></PathWrapSet></GeometryPath>
      <max_isometric_force>500</max_isometric_force><optimal_fiber_length>0.1</optimal_fiber_length>
      <tendon_slack_length>0.2</tendon_slack_length><pennation_angle_at_optimal>0.1</pennation_angle_at_optimal>
    </Millard2012EquilibriumMuscle>
    <Blankevoort1991Ligament name="lig">
      <GeometryPath name="path"><PathPointSet><objects>
        <PathPoint name="a"><socket_parent_frame>/ground</socket_parent_frame>
          <location>0 0.01 0</location></PathPoint>
        <PathPoint name="b"><socket_parent_frame>/bodyset/forearm</socket_parent_frame>
          <location>0 -0.01 0</location></PathPoint>
      </objects></PathPointSet></GeometryPath>
      <linear_stiffness>1000</linear_stiffness><slack_length>0.02</slack_length>
    </Blankevoort1991Ligament>
  </objects></ForceSet>
</Model></OpenSimDocument>
"#;

/// Values that have broken numeric readers: non-finite, overflowing, empty, wrong arity.
const HOSTILE: [&str; 10] = [
    "nan",
    "inf",
    "-1e400",
    "",
    "1 2",
    "0 0 0 0 0 0 0",
    "-0",
    "1e-320",
    "x",
    "/bodyset/nowhere",
];

/// Replaces the text of the `k`-th element (counted over `>text<` runs) by `value`.
fn swap_text(xml: &str, k: usize, value: &str) -> String {
    let runs: Vec<(usize, usize)> = xml
        .match_indices('>')
        .filter_map(|(i, _)| {
            let rest = &xml[i + 1..];
            let end = rest.find('<')?;
            (end > 0 && !rest[..end].trim().is_empty()).then_some((i + 1, i + 1 + end))
        })
        .collect();
    if runs.is_empty() {
        return xml.to_string();
    }
    let (a, b) = runs[k % runs.len()];
    format!("{}{}{}", &xml[..a], value, &xml[b..])
}

fn read_and_pose(text: &str) {
    if let Ok(model) = parse_model(text, Path::new("fuzz.osim")) {
        let q: Vec<f64> = model.coordinates.iter().map(|c| c.default_value).collect();
        let _ = Kinematics::new(&model, &q);
    }
}

fn lenhart() -> Option<String> {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(here.join("data/lenhart2015/lenhart2015.osim")).ok()
}

proptest! {
    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        if let Ok(text) = std::str::from_utf8(&bytes) {
            read_and_pose(text);
        }
    }

    #[test]
    fn mutated_models_never_panic(
        edits in edits(1..12),
    ) {
        let bytes = mutate(SMALL.as_bytes().to_vec(), &edits);
        if let Ok(text) = std::str::from_utf8(&bytes) {
            read_and_pose(text);
        }
    }

    #[test]
    fn hostile_values_never_panic(
        swaps in proptest::collection::vec((any::<usize>(), 0..HOSTILE.len()), 1..4),
    ) {
        let mut text = SMALL.to_string();
        for (k, v) in swaps {
            text = swap_text(&text, k, HOSTILE[v]);
        }
        read_and_pose(&text);
    }
}

/// At most 256 cases, a tenth of `PROPTEST_CASES` (25 in CI): each case reads the 860 kB model.
/// A `proptest!` block would let `PROPTEST_CASES` replace the cap, so the property runs through
/// arthro-test-support's `run_property`.
fn lenhart_config() -> ProptestConfig {
    capped_config(10, 256)
}

#[test]
fn hostile_values_in_lenhart2015_never_panic() {
    let Some(text) = lenhart() else { return };
    run_property(
        lenhart_config(),
        file!(),
        "hostile_values_in_lenhart2015_never_panic",
        (any::<usize>(), 0..HOSTILE.len()),
        |(k, v)| {
            read_and_pose(&swap_text(&text, k, HOSTILE[v]));
            Ok(())
        },
    );
}

#[test]
fn the_lenhart2015_property_is_capped_at_256_cases() {
    // Whatever PROPTEST_CASES says (arthro-test-support's tests/cap.rs runs the same cap in a
    // child with PROPTEST_CASES=100000).
    let cases = lenhart_config().cases;
    assert!((1..=256).contains(&cases), "{cases}");
}

#[test]
fn the_unmutated_seed_reads() {
    let model = parse_model(SMALL, Path::new("small.osim")).expect("the seed is a valid model");
    // The ground is body 0, then the model's own bodies.
    assert_eq!((model.bodies.len(), model.coordinates.len()), (2, 1));
    assert_eq!((model.muscles.len(), model.ligaments.len()), (1, 1));
    assert!(
        lenhart().is_some(),
        "the project's copy of lenhart2015 is missing"
    );
}
