//! Unit tests of `trial.rs`.

use super::*;

fn all_canonical(t: Vec<f64>, base: f64) -> Trial {
    let n = t.len();
    let mut trial = Trial::new(t).unwrap();
    for (k, c) in CanonicalChannel::ALL.into_iter().enumerate() {
        let v = (0..n).map(|i| base + k as f64 + 0.1 * i as f64).collect();
        trial.push_channel(c.name(), c.unit(), v).unwrap();
    }
    trial
}

#[test]
fn canonical_names_are_the_issue_list() {
    // The list of issue 5, in order.
    let expected = "fe_deg, aa_deg, ie_deg, ml_mm, ap_mm, si_mm, force_ml_N, force_ap_N, \
                    force_si_N, moment_fe_Nm, moment_aa_Nm, moment_ie_Nm";
    let names: Vec<&str> = CanonicalChannel::ALL.iter().map(|c| c.name()).collect();
    assert_eq!(names.join(", "), expected);
    for c in CanonicalChannel::ALL {
        assert_eq!(unit_from_name(c.name()), c.unit());
        assert_eq!(CanonicalChannel::from_name(c.name()), Some(c));
    }
}

#[test]
fn mirroring_flips_exactly_the_x_odd_components() {
    let trial = all_canonical(vec![0.0, 0.01], 1.0)
        .with_channel("cop_ml_mm", "mm", vec![3.0, 4.0])
        .unwrap();
    let m = trial.mirrored_x_with(&["cop_ml_mm"]);
    assert!(m.metadata.mirrored_x);
    // Expected signs from the derivation M = diag(-1,1,1): vectors v' = M v, pseudo-vectors
    // w' = -M w.
    let flipped = [
        "ml_mm",
        "aa_deg",
        "ie_deg",
        "force_ml_N",
        "moment_aa_Nm",
        "moment_ie_Nm",
        "cop_ml_mm",
    ];
    for c in trial.channels() {
        let sign = if flipped.contains(&c.name()) {
            -1.0
        } else {
            1.0
        };
        let got = m.values(c.name()).unwrap();
        for (a, b) in got.iter().zip(c.values()) {
            assert_eq!(*a, sign * b, "{}", c.name());
        }
    }
    let twice = trial.mirrored_x().mirrored_x();
    assert_eq!(twice, trial);
}

#[test]
fn mirroring_matches_reflection_of_a_moment_cross_product() {
    // m = r x f computed in the reflected frame equals -M (r x f): checks the pseudo-vector
    // rule used above against the cross-product definition.
    let r = [0.3, -1.2, 2.0];
    let f = [5.0, 7.0, -11.0];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let reflect = |v: [f64; 3]| [-v[0], v[1], v[2]];
    let m = cross(r, f);
    let m_reflected = cross(reflect(r), reflect(f));
    assert_eq!(m_reflected, [m[0], -m[1], -m[2]]);
}

#[test]
fn time_base_must_increase() {
    assert!(Trial::new(vec![]).is_err());
    assert!(Trial::new(vec![0.0, 0.0]).is_err());
    assert!(Trial::new(vec![0.0, f64::NAN]).is_err());
    let err = Trial::new(vec![0.0, 0.2, 0.1]).unwrap_err();
    assert!(err.to_string().contains("time sample 3"), "{err}");
}

#[test]
fn channels_are_checked() {
    let t = Trial::new(vec![0.0, 1.0]).unwrap();
    assert!(t.clone().with_channel("a", "", vec![1.0]).is_err());
    assert!(
        t.clone()
            .with_channel(TIME_COLUMN, "s", vec![1.0, 2.0])
            .is_err()
    );
    let t = t.with_channel("a", "", vec![1.0, 2.0]).unwrap();
    assert!(t.clone().with_channel("a", "", vec![1.0, 2.0]).is_err());
    assert!(matches!(
        t.require("b"),
        Err(DataError::MissingColumn { .. })
    ));
}

#[test]
fn cut_keeps_inclusive_range() {
    let t = Trial::new(vec![0.0, 0.1, 0.2, 0.3, 0.4])
        .unwrap()
        .with_channel("x", "", vec![0.0, 1.0, 2.0, 3.0, 4.0])
        .unwrap();
    let c = t.cut(0.1, 0.3).unwrap();
    assert_eq!(c.time_s(), [0.1, 0.2, 0.3]);
    assert_eq!(c.values("x").unwrap(), [1.0, 2.0, 3.0]);
    assert!(t.cut(0.31, 0.39).is_err());
    assert!(t.cut(0.3, 0.1).is_err());
    assert!(t.cut(f64::NAN, 0.1).is_err());
}

#[test]
fn sampling_rate_detects_even_spacing() {
    let t = Trial::new((0..101).map(|i| i as f64 * 0.01).collect()).unwrap();
    approx::assert_relative_eq!(t.sampling_rate_hz().unwrap(), 100.0, max_relative = 1e-12);
    let t = Trial::new(vec![0.0, 0.01, 0.03]).unwrap();
    assert_eq!(t.sampling_rate_hz(), None);
}

#[test]
fn side_from_subject_code() {
    assert_eq!(Side::from_subject_code("K1L"), Some(Side::Left));
    assert_eq!(Side::from_subject_code("K5R"), Some(Side::Right));
    assert_eq!(Side::from_subject_code("K5"), None);
    assert_eq!(Side::parse("Left"), Some(Side::Left));
}

proptest::proptest! {
    // Mirroring is an involution (M^2 = I), exactly: negation is exact in floating point.
    #[test]
    fn mirroring_twice_is_the_identity(
        values in proptest::collection::vec(-1e4..1e4f64, 12 * 3)
    ) {
        let mut t = Trial::new(vec![0.0, 0.01, 0.02]).unwrap();
        for (k, c) in CanonicalChannel::ALL.into_iter().enumerate() {
            t.push_channel(c.name(), c.unit(), values[3 * k..3 * k + 3].to_vec()).unwrap();
        }
        let m = t.mirrored_x();
        proptest::prop_assert_eq!(m.mirrored_x(), t.clone());
        for c in CanonicalChannel::ALL {
            let sign = if c.is_odd_under_mirror_x() { -1.0 } else { 1.0 };
            for (a, b) in m.canonical(c).unwrap().iter().zip(t.canonical(c).unwrap()) {
                proptest::prop_assert_eq!(*a, sign * b);
            }
        }
    }
}

#[test]
fn only_an_unmirrored_left_knee_is_mirrored_into_the_right_knee_frame() {
    // A left knee as recorded is mirrored (ml_mm changes sign, the flag is set); a right knee,
    // a knee of unknown side and an already mirrored left knee come back unchanged.
    let recorded = all_canonical(vec![0.0, 0.01], 1.0);
    let ml = |t: &Trial| t.canonical(CanonicalChannel::Ml).unwrap()[0];
    let mut left = recorded.clone();
    left.metadata.side = Some(Side::Left);
    assert!(left.is_unmirrored_left_knee());
    let right_frame = left.to_right_knee_frame();
    assert_eq!(ml(&right_frame), -ml(&left));
    assert!(right_frame.metadata.mirrored_x && !right_frame.is_unmirrored_left_knee());
    assert_eq!(right_frame.to_right_knee_frame(), right_frame);
    let mut right = recorded.clone();
    right.metadata.side = Some(Side::Right);
    assert_eq!(right.to_right_knee_frame(), right);
    assert_eq!(recorded.to_right_knee_frame(), recorded);
}
