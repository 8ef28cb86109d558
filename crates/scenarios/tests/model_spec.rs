//! The joint-model specification: round trips, the key each error names, the earlier implant
//! manifest, and models built from a specification against the same models built directly.

use std::path::Path;

use arthro_contact::{ContactModel, ContactOptions, FreglyLaw};
use arthro_geometry::{
    Implant, ImplantPreset, JointCoordinates, LengthUnit, StlOptions, read_stl, write_stl_to,
};
use arthro_scenarios::{
    BuildOptions, ContactSpec, ImplantSpec, JointModelSpec, LawSpec, LigamentSlack, LigamentSpec,
    ModelSpecError, Placement, PoseSpec, PresetImplant, StlImplant,
};

const PRESET: &str = "[implant]\nkind = \"preset\"\npreset = \"ultra-congruent\"\nelement_size_mm = 2.0\n\n[law]\nkind = \"fregly\"\n";

const LIGAMENTS: &str = "\n[[ligament]]\nname = \"MCL\"\nstiffness_N = 2000.0\ntransition_strain = 0.06\nfemoral_point_mm = [-40.0, 0.0, 0.0]\ntibial_point_mm = [-38.0, -5.0, -30.0]\nreference_strain = 0.02\nreference_pose = { si_mm = 37.0 }\n\n[[ligament]]\nname = \"LCL\"\nstiffness_N = 2000.0\ntransition_strain = 0.06\nfemoral_point_mm = [40.0, 0.0, 0.0]\ntibial_point_mm = [45.0, -5.0, -30.0]\nslack_length_mm = 45.0\n";

/// A specification with every kind of key set.
fn full_spec() -> JointModelSpec {
    JointModelSpec {
        implant: ImplantSpec::Stl(StlImplant {
            femur: "f.stl".into(),
            insert: "sub/i.stl".into(),
            unit: LengthUnit::Metre,
            insert_thickness_mm: 6.5,
            femur_placement: Some(Placement {
                translation_mm: [0.0, -8.0, -15.0],
                rotation_deg: [1.0, 2.0, 3.0],
            }),
            insert_placement: None,
        }),
        law: LawSpec::Linear {
            modulus_mpa: 463.0,
            poisson: 0.3,
        },
        contact: ContactSpec {
            window_mm: Some(2.5),
            friction: Some(0.04),
            elastic_slip_mm: None,
        },
        ligaments: vec![
            LigamentSpec {
                name: "sMCL".into(),
                stiffness_n: 2000.0,
                transition_strain: 0.06,
                femoral_point_mm: [-40.0, 0.0, 0.0],
                tibial_point_mm: [-38.0, -5.0, -30.0],
                slack: LigamentSlack::ReferenceStrain {
                    strain: 0.02,
                    pose: PoseSpec {
                        si_mm: 37.0,
                        fe_deg: 10.0,
                        ..PoseSpec::default()
                    },
                },
            },
            LigamentSpec {
                name: "LCL".into(),
                stiffness_n: 1500.0,
                transition_strain: 0.05,
                femoral_point_mm: [40.0, 0.0, 0.0],
                tibial_point_mm: [45.0, -5.0, -30.0],
                slack: LigamentSlack::Length(45.0),
            },
        ],
        start: Some(PoseSpec {
            si_mm: 37.2,
            ..PoseSpec::default()
        }),
    }
}

#[test]
fn specifications_round_trip_through_toml() {
    let presets = [
        JointModelSpec::preset(ImplantPreset::CruciateRetaining),
        JointModelSpec::new(ImplantSpec::Preset(PresetImplant {
            element_size_mm: Some(2.0),
            femur_element_size_mm: Some(1.0),
            insert_element_size_mm: Some(1.8),
            ..PresetImplant::new(ImplantPreset::UltraCongruent)
        })),
    ];
    for spec in presets.into_iter().chain([full_spec()]) {
        let text = spec.to_toml_string().unwrap();
        let back = JointModelSpec::from_toml_str(&text).unwrap();
        assert_eq!(back, spec, "{text}");
        // Through serde too (the Serialize / Deserialize impls).
        let via_serde: JointModelSpec = toml::from_str(&toml::to_string(&spec).unwrap()).unwrap();
        assert_eq!(via_serde, spec);
    }
    // A text with omitted defaults reads as the defaults written out.
    let spec = JointModelSpec::from_toml_str(&format!("{PRESET}{LIGAMENTS}")).unwrap();
    assert_eq!(spec.law, LawSpec::default());
    assert_eq!(spec.ligaments.len(), 2);
    let again = JointModelSpec::from_toml_str(&spec.to_toml_string().unwrap()).unwrap();
    assert_eq!(again, spec);
}

/// The error of reading `text`; its key and its rendering.
fn key_of(text: &str) -> (String, String) {
    let err = JointModelSpec::from_toml_str(text).expect_err(text);
    (err.key().to_string(), err.to_string())
}

#[test]
fn each_error_names_its_key() {
    let stl = "[implant]\nkind = \"stl\"\nfemur = \"f.stl\"\ninsert = \"i.stl\"\nunit = \"mm\"\ninsert_thickness_mm = 6.0\n\n[law]\nkind = \"fregly\"\n";
    let cases: Vec<(String, &str, &str)> = vec![
        // Deep inside an array of tables, wrong type and out of range.
        (
            format!(
                "{PRESET}{}",
                LIGAMENTS.replace(
                    "stiffness_N = 2000.0\ntransition_strain = 0.06\nfemoral_point_mm = [40.0",
                    "stiffness_N = \"stiff\"\ntransition_strain = 0.06\nfemoral_point_mm = [40.0"
                )
            ),
            "ligament[1].stiffness_N",
            "line 20, column 15",
        ),
        (
            format!(
                "{PRESET}{}",
                LIGAMENTS.replace(
                    "stiffness_N = 2000.0\ntransition_strain = 0.06\nfemoral_point_mm = [40.0",
                    "stiffness_N = -5.0\ntransition_strain = 0.06\nfemoral_point_mm = [40.0"
                )
            ),
            "ligament[1].stiffness_N",
            "non-negative",
        ),
        (
            format!(
                "{PRESET}{}",
                LIGAMENTS.replace(
                    "reference_pose = { si_mm = 37.0 }",
                    "reference_pose = { si_mm = nan }"
                )
            ),
            "ligament[0].reference_pose.si_mm",
            "non-finite",
        ),
        (
            format!(
                "{PRESET}{}",
                LIGAMENTS.replace("slack_length_mm = 45.0\n", "")
            ),
            "ligament[1]",
            "exactly one of slack_length_mm and reference_strain",
        ),
        (
            format!(
                "{PRESET}{}",
                LIGAMENTS.replace("name = \"LCL\"", "name = \"MCL\"")
            ),
            "ligament[1].name",
            "two ligaments",
        ),
        (
            format!(
                "{PRESET}{}",
                LIGAMENTS.replace(
                    "femoral_point_mm = [40.0, 0.0, 0.0]",
                    "femoral_point_mm = [40.0, 0.0]"
                )
            ),
            "ligament[1].femoral_point_mm",
            "length 2",
        ),
        (
            stl.replace("unit = \"mm\"", "unit = \"in\""),
            "implant.unit",
            "\"in\"",
        ),
        (
            stl.replace("insert_thickness_mm = 6.0", "insert_thickness_mm = 0.0"),
            "implant.insert_thickness_mm",
            "(0, 500] mm",
        ),
        (
            stl.replace("unit = \"mm\"\n", ""),
            "implant.unit",
            "missing",
        ),
        (
            format!("{stl}\n[implant.femur_placement]\ntranslation_mm = [0.0, inf, 0.0]\n")
                .replace("\n[law]\nkind = \"fregly\"\n", "")
                + "\n[law]\nkind = \"fregly\"\n",
            "implant.femur_placement.translation_mm",
            "non-finite",
        ),
        (
            stl.replace("unit = \"mm\"", "unit = \"mm\"\nelement_size_mm = 1.0"),
            "implant.element_size_mm",
            "does not apply",
        ),
        (
            PRESET.replace("ultra-congruent", "posterior-stabilised"),
            "implant.preset",
            "unknown preset",
        ),
        (
            PRESET.replace("element_size_mm = 2.0", "element_size_mm = 50.0"),
            "implant.element_size_mm",
            "(0, 5] mm",
        ),
        (
            PRESET.replace("kind = \"preset\"", "kind = \"obj\""),
            "implant.kind",
            "unknown implant kind",
        ),
        (
            PRESET.replace("kind = \"fregly\"", "kind = \"linear\""),
            "law.modulus_MPa",
            "missing",
        ),
        (
            PRESET.replace("kind = \"fregly\"", "kind = \"fregly\"\npoisson = 0.7"),
            "law.poisson",
            "poisson_ratio",
        ),
        (
            PRESET.replace("kind = \"fregly\"", "kind = \"fregly\"\nexponent = 0.5"),
            "law.exponent",
            "fregly law",
        ),
        (
            PRESET.replace("kind = \"fregly\"", "kind = \"fregly\"\nbogus = 1"),
            "law.bogus",
            "unknown field `bogus`",
        ),
        (
            format!("{PRESET}\n[contact]\nwindow_mm = -1.0\n"),
            "contact.window_mm",
            "(0, 500] mm",
        ),
        (
            format!("{PRESET}\n[start]\nsi_mm = nan\n"),
            "start.si_mm",
            "non-finite",
        ),
        (
            format!("{PRESET}\n[start]\nsi = 1.0\n"),
            "start.si",
            "unknown field `si`",
        ),
        (
            PRESET.replace("[law]\nkind = \"fregly\"\n", ""),
            "",
            "missing field `law`",
        ),
        // The earlier manifest: its own keys are named.
        (
            "unit = \"in\"\ninsert_thickness_mm = 6\n".into(),
            "unit",
            "unknown length unit",
        ),
        (
            "unit = \"mm\"\ninsert_thickness_mm = 0\n".into(),
            "insert_thickness_mm",
            "(0, 500] mm",
        ),
        (
            "unit = \"mm\"\ninsert_thickness_mm = 6\nfoo = 1\n".into(),
            "foo",
            "unknown field",
        ),
        (
            "unit = \"mm\"\ninsert_thickness_mm = 6\n[femur]\nrotation_deg = [nan, 0, 0]\n".into(),
            "femur.rotation_deg",
            "non-finite",
        ),
    ];
    for (text, key, says) in cases {
        let (got, message) = key_of(&text);
        assert_eq!(got, key, "{message}\n--- in ---\n{text}");
        assert!(message.contains(says), "{message} should say {says:?}");
        if !key.is_empty() {
            assert!(message.contains(&format!("key `{key}`")), "{message}");
        }
    }
}

#[test]
fn errors_of_a_file_name_the_file_and_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.toml");
    std::fs::write(
        &path,
        PRESET.replace("element_size_mm = 2.0", "element_size_mm = \"x\""),
    )
    .unwrap();
    let err = JointModelSpec::from_path(&path).unwrap_err();
    assert_eq!(err.file(), Some(path.as_path()));
    let message = err.to_string();
    assert!(message.contains(&path.display().to_string()), "{message}");
    assert!(
        message.contains("key `implant.element_size_mm` (line 4, column 19)"),
        "{message}"
    );
    // A build error: the STL file is missing; the key and both files are named.
    let stl = "[implant]\nkind = \"stl\"\nfemur = \"nowhere.stl\"\ninsert = \"i.stl\"\nunit = \"mm\"\ninsert_thickness_mm = 6.0\n\n[law]\nkind = \"fregly\"\n";
    std::fs::write(&path, stl).unwrap();
    let Err(err) = JointModelSpec::load(&path, &BuildOptions::default()) else {
        panic!("no such STL file");
    };
    assert!(matches!(err, ModelSpecError::Build { .. }), "{err:?}");
    assert_eq!(err.key(), "implant.femur");
    let message = err.to_string();
    assert!(message.contains(&path.display().to_string()), "{message}");
    let femur = dir.path().join("nowhere.stl");
    assert!(
        std::error::Error::source(&err)
            .unwrap()
            .to_string()
            .contains(&femur.display().to_string()),
        "{message}"
    );
    // A file that is not there.
    let err = JointModelSpec::from_path(dir.path().join("none.toml")).unwrap_err();
    assert!(matches!(err, ModelSpecError::Io { .. }));
}

#[test]
fn the_earlier_manifest_reads_as_an_stl_implant_with_the_fregly_law() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reproductions/implants/cams-innex.toml");
    let spec = JointModelSpec::from_path(&path).unwrap();
    let dir = path.parent().unwrap();
    let expected = JointModelSpec::new(ImplantSpec::Stl(StlImplant {
        femur: dir
            .join("../../../shared/data/implants/cams-innex/femur_implant_Mplus_JWI_contact.stl"),
        insert: dir.join("../../../shared/data/implants/cams-innex/tibia_inlay_JWI_contact.stl"),
        unit: LengthUnit::Metre,
        insert_thickness_mm: 6.0,
        femur_placement: Some(Placement {
            translation_mm: [0.0, -8.0, -15.0],
            rotation_deg: [0.0, 0.0, 0.0],
        }),
        insert_placement: Some(Placement::default()),
    }));
    assert_eq!(spec, expected);
    assert_eq!(
        spec.law,
        LawSpec::Fregly {
            eps0: 0.0257,
            p0_mpa: 15.9,
            exponent: 3.0,
            poisson: 0.46
        }
    );
    // Defaults of the manifest: femur.stl and insert.stl beside it, identity placements.
    let minimal =
        JointModelSpec::from_toml_str("unit = \"mm\"\ninsert_thickness_mm = 6\n").unwrap();
    let ImplantSpec::Stl(s) = &minimal.implant else {
        panic!("an STL implant")
    };
    assert_eq!(
        (s.femur.as_path(), s.insert.as_path()),
        (Path::new("femur.stl"), Path::new("insert.stl"))
    );
    assert_eq!(s.femur_placement, Some(Placement::default()));
}

/// The contact force of `model` at a pose 0.3 mm below the nominal one at 20 deg of flexion.
fn probe<L: arthro_contact::PressureLaw>(
    model: &ContactModel<L>,
    nominal: JointCoordinates,
) -> arthro_geometry::Wrench {
    let q = JointCoordinates {
        fe: 20f64.to_radians(),
        si: nominal.si - 0.3,
        ..nominal
    };
    model.evaluate(&q, &mut model.new_cache()).unwrap().wrench
}

#[test]
fn a_built_preset_is_the_preset_built_directly() {
    // Reference: arthro-contact's own constructor on arthro-geometry's implant at the same
    // element sizes with the law's paper parameters.
    let spec = JointModelSpec::new(ImplantSpec::Preset(PresetImplant {
        femur_element_size_mm: Some(1.0),
        insert_element_size_mm: Some(1.8),
        ..PresetImplant::new(ImplantPreset::UltraCongruent)
    }));
    let built = spec.build(&BuildOptions::default()).unwrap();
    let mut params = ImplantPreset::UltraCongruent.params();
    params.femur.element_size_mm = 1.0;
    params.insert.element_size_mm = 1.8;
    let implant = Implant::build(params).unwrap();
    let direct = ContactModel::from_implant(&implant, FreglyLaw::default()).unwrap();
    let nominal = implant.nominal_coordinates();
    assert_eq!(
        built.implant.as_ref().unwrap().femur().len(),
        implant.femur().len()
    );
    let w = probe(built.model.contact(), nominal);
    assert!(w.force.z < -100.0, "in contact: {w:?}");
    assert_eq!(w, probe(&direct, nominal));
    assert_eq!(built.start, None);
}

#[test]
fn a_built_stl_implant_is_placed_as_the_manifest_says() {
    // The preset's surfaces written in metres, the femur shifted up 1 mm in the file and placed
    // back down by the specification: the same contact as the preset's meshes unshifted.
    let dir = tempfile::tempdir().unwrap();
    let implant = Implant::build(
        ImplantPreset::UltraCongruent
            .params()
            .with_element_size(2.0),
    )
    .unwrap();
    let up = arthro_geometry::Pose::translation(0.0, 0.0, 1.0);
    arthro_data::write_atomic(&dir.path().join("f.stl"), |w| {
        write_stl_to(w, &implant.femur().transformed(&up), LengthUnit::Metre)
    })
    .unwrap();
    arthro_data::write_atomic(&dir.path().join("i.stl"), |w| {
        write_stl_to(w, implant.insert(), LengthUnit::Metre)
    })
    .unwrap();
    let text = "[implant]\nkind = \"stl\"\nfemur = \"f.stl\"\ninsert = \"i.stl\"\nunit = \"m\"\ninsert_thickness_mm = 6.0\n\n[implant.femur_placement]\ntranslation_mm = [0.0, 0.0, -1.0]\n\n[law]\nkind = \"fregly\"\n\n[contact]\nwindow_mm = 2.0\n";
    std::fs::write(dir.path().join("model.toml"), text).unwrap();
    let built =
        JointModelSpec::load(dir.path().join("model.toml"), &BuildOptions::default()).unwrap();
    assert_eq!(built.model.contact().options().window, 2.0);
    // Reference: the files read back (STL holds 32-bit floats), placed by hand, and the
    // joint model built from those meshes directly.
    let opts = StlOptions::new(LengthUnit::Metre);
    let (femur, _) = read_stl(dir.path().join("f.stl"), &opts).unwrap();
    let (insert, _) = read_stl(dir.path().join("i.stl"), &opts).unwrap();
    let femur = femur.transformed(&arthro_geometry::Pose::translation(0.0, 0.0, -1.0));
    let direct =
        arthro_scenarios::JointModel::from_meshes(&femur, &insert, 6.0, FreglyLaw::default())
            .unwrap()
            .with_contact_options(ContactOptions {
                window: 2.0,
                ..ContactOptions::default()
            })
            .unwrap();
    let nominal = implant.nominal_coordinates();
    let (a, b) = (
        probe(built.model.contact(), nominal),
        probe(direct.contact(), nominal),
    );
    assert!(a.force.z < -100.0, "in contact: {a:?}");
    assert_eq!(a, b);
    // The legacy spelling of the same placement gives the same model.
    std::fs::write(
        dir.path().join("implant.toml"),
        "unit = \"m\"\ninsert_thickness_mm = 6.0\nfemur_stl = \"f.stl\"\ninsert_stl = \"i.stl\"\n[femur]\ntranslation_mm = [0.0, 0.0, -1.0]\n",
    )
    .unwrap();
    let legacy =
        JointModelSpec::load(dir.path().join("implant.toml"), &BuildOptions::default()).unwrap();
    let same = text
        .replace("\n[contact]\nwindow_mm = 2.0\n", "")
        .replace("[law]", "[implant.insert_placement]\n\n[law]");
    std::fs::write(dir.path().join("same.toml"), same).unwrap();
    let current =
        JointModelSpec::load(dir.path().join("same.toml"), &BuildOptions::default()).unwrap();
    assert_eq!(
        probe(legacy.model.contact(), nominal),
        probe(current.model.contact(), nominal)
    );
}
