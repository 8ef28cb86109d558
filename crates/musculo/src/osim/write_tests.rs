use std::path::PathBuf;

use super::*;
use crate::model::Model;
use crate::osim::parse_model;

fn lenhart() -> Option<(PathBuf, String)> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for dir in [
        manifest.join("data/lenhart2015"),
        manifest.join("../../../shared/data/models/lenhart2015"),
    ] {
        let p = dir.join("lenhart2015.osim");
        if let Ok(t) = std::fs::read_to_string(&p) {
            return Some((p, t));
        }
    }
    assert!(
        !std::env::var("CI").is_ok_and(|v| v == "true"),
        "lenhart2015.osim not found (CI=true: a missing data set fails)"
    );
    None
}

/// The edited text read back as if it were the source file (so mesh files resolve alike).
fn reread(text: &str, source: &Path) -> Model {
    parse_model(text, source).unwrap()
}

const CRUCIATES: [&str; 4] = ["ACLpl", "ACLam", "PCLal", "PCLpm"];

#[test]
fn no_edit_write_is_the_source_and_reads_back_identical() {
    let Some((path, text)) = lenhart() else {
        return;
    };
    let (out, report) = edit_osim(&text, &path, &[]).unwrap();
    assert_eq!(out, text, "an edit-free write keeps every byte");
    assert!(report.removed.is_empty());
    assert_eq!(reread(&out, &path), reread(&text, &path));
    // Through the file writer too.
    let dir = tempfile_dir();
    let copy = dir.join("copy.osim");
    write_edited_model(&path, &copy, &[]).unwrap();
    assert_eq!(std::fs::read_to_string(&copy).unwrap(), text);
}

#[test]
fn removing_the_cruciates_removes_them_and_only_them() {
    let Some((path, text)) = lenhart() else {
        return;
    };
    let before = reread(&text, &path);
    let names: Vec<String> = before
        .ligaments
        .iter()
        .map(|l| l.name.clone())
        .filter(|n| CRUCIATES.iter().any(|c| n.starts_with(c)))
        .collect();
    // lenhart2015: ACLpl1-6, ACLam1-6, PCLal1-5, PCLpm1-5.
    assert_eq!(names.len(), 22);
    let edits: Vec<OsimEdit> = names
        .iter()
        .map(|n| OsimEdit::Remove(ComponentRef::typed("Blankevoort1991Ligament", n.clone())))
        .collect();
    let (out, report) = edit_osim(&text, &path, &edits).unwrap();
    assert_eq!(report.removed.len(), 22);
    assert!(report.removed.iter().all(|r| r.referred_to.is_none()));
    let after = reread(&out, &path);
    let kept: Vec<(&str, f64, f64)> = before
        .ligaments
        .iter()
        .filter(|l| !names.contains(&l.name))
        .map(|l| (l.name.as_str(), l.linear_stiffness, l.slack_length))
        .collect();
    let got: Vec<(&str, f64, f64)> = after
        .ligaments
        .iter()
        .map(|l| (l.name.as_str(), l.linear_stiffness, l.slack_length))
        .collect();
    assert_eq!(got, kept);
    assert_eq!(after.muscles, before.muscles);
    assert_eq!(after.contacts, before.contacts);
    assert_eq!(after.coordinates, before.coordinates);
    assert!(!out.contains("ACLpl") && !out.contains("PCLpm"));
    // Whole lines went: the file is shorter by exactly the removed elements' lines.
    let removed_lines: usize = (text.lines().count()) - out.lines().count();
    assert!(removed_lines > 22 * 30, "{removed_lines}");
}

#[test]
fn set_property_reads_back_as_set() {
    let Some((path, text)) = lenhart() else {
        return;
    };
    let edits = [
        OsimEdit::SetProperty {
            component: ComponentRef::named("MCLd1"),
            property: "linear_stiffness".into(),
            value: "1234.5".into(),
        },
        OsimEdit::SetProperty {
            component: ComponentRef::named("pf_contact"),
            property: "use_lumped_contact_model".into(),
            value: "false".into(),
        },
    ];
    let (out, _) = edit_osim(&text, &path, &edits).unwrap();
    let (mut before, after) = (reread(&text, &path), reread(&out, &path));
    let i = before
        .ligaments
        .iter()
        .position(|l| l.name == "MCLd1")
        .unwrap();
    assert_eq!(after.ligaments[i].linear_stiffness, 1234.5);
    let c = before
        .contacts
        .iter()
        .position(|c| c.name == "pf_contact")
        .unwrap();
    assert!(!after.contacts[c].use_lumped_contact_model);
    // Everything else as it was.
    before.ligaments[i].linear_stiffness = 1234.5;
    before.contacts[c].use_lumped_contact_model = false;
    assert_eq!(after, before);
}

#[test]
fn replacing_and_renaming_a_contact_mesh_reads_back_as_intended() {
    let Some((path, text)) = lenhart() else {
        return;
    };
    let with = ContactMeshEdit {
        mesh_file: Some("lenhart2015-R-tibia-cartilage.stl".into()),
        frame: Some("/bodyset/tibia_proximal_r".into()),
        location: Some(Vector3::new(0.001, -0.002, 0.003)),
        orientation: Some(Vector3::new(0.1, -0.2, 0.3)),
        elastic_modulus: Some(463e6),
        poissons_ratio: Some(0.46),
        thickness: Some(0.006),
        use_variable_thickness: Some(false),
        mesh_back_file: Some(String::new()),
    };
    let edits = [
        OsimEdit::ReplaceContactMesh {
            mesh: "patella_cartilage".into(),
            with,
        },
        OsimEdit::Rename {
            component: ComponentRef::named("patella_cartilage"),
            to: "patella_button".into(),
        },
    ];
    let (out, _) = edit_osim(&text, &path, &edits).unwrap();
    let after = reread(&out, &path);
    let m = after
        .contact_meshes
        .iter()
        .find(|m| m.name == "patella_button")
        .expect("renamed");
    assert_eq!(
        m.frame,
        after.frame_index("/bodyset/tibia_proximal_r").unwrap()
    );
    let expected = crate::osim::xml::body_fixed_xyz(Vector3::new(0.1, -0.2, 0.3));
    assert!((m.in_frame.translation.vector - Vector3::new(0.001, -0.002, 0.003)).norm() < 1e-15);
    assert!(m.in_frame.rotation.angle_to(&expected) < 1e-15);
    assert_eq!(m.mesh_file.given, "lenhart2015-R-tibia-cartilage.stl");
    assert!(m.mesh_file.resolved.is_some());
    assert_eq!(
        (m.elastic_modulus, m.poissons_ratio, m.thickness),
        (463e6, 0.46, 0.006)
    );
    assert!(m.mesh_back_file.is_none());
    // The contact that cast from it follows the rename.
    let pf = after
        .contacts
        .iter()
        .find(|c| c.name == "pf_contact")
        .unwrap();
    assert_eq!(after.contact_meshes[pf.casting_mesh].name, "patella_button");
    // (the patella body keeps its display `Mesh` of that name: not a socket target)
    assert!(!out.contains("/contactgeometryset/patella_cartilage"));
}

#[test]
fn an_added_component_is_read() {
    let Some((path, text)) = lenhart() else {
        return;
    };
    let spring = r#"<SpringGeneralizedForce name="extra_spring">
					<coordinate>knee_add_r</coordinate>
					<stiffness>12.5</stiffness>
					<rest_length>0</rest_length>
					<viscosity>0</viscosity>
				</SpringGeneralizedForce>"#;
    let edits = [OsimEdit::Add {
        set: "ForceSet".into(),
        xml: spring.into(),
    }];
    let (out, _) = edit_osim(&text, &path, &edits).unwrap();
    let (before, after) = (reread(&text, &path), reread(&out, &path));
    assert_eq!(after.springs.len(), before.springs.len() + 1);
    let s = after.springs.last().unwrap();
    assert_eq!((s.name.as_str(), s.stiffness), ("extra_spring", 12.5));
    assert_eq!(after.coordinates[s.coordinate].name, "knee_add_r");
}

const SMALL: &str = r#"<OpenSimDocument Version="40000"><Model name="m">
  <BodySet><objects>
    <Body name="a"><mass>1</mass></Body>
  </objects></BodySet>
  <ForceSet>
    <objects>
      <Blankevoort1991Ligament name="L1"><linear_stiffness>1</linear_stiffness></Blankevoort1991Ligament>
      <Thing name="watcher"><socket_force>/forceset/L1</socket_force></Thing>
      <Thing name="watcher2"><socket_x>../watcher</socket_x></Thing>
      <Thing name="L1"><socket_x>/bodyset/a</socket_x></Thing>
    </objects>
  </ForceSet>
</Model></OpenSimDocument>"#;

#[test]
fn removal_takes_what_refers_to_it_transitively() {
    let p = Path::new("small.osim");
    let (out, report) = edit_osim(
        SMALL,
        p,
        &[OsimEdit::Remove(ComponentRef::typed(
            "Blankevoort1991Ligament",
            "L1",
        ))],
    )
    .unwrap();
    let removed: Vec<(&str, Option<&str>)> = report
        .removed
        .iter()
        .map(|r| (r.element.as_str(), r.referred_to.as_deref()))
        .collect();
    assert_eq!(
        removed,
        [
            ("Blankevoort1991Ligament name=\"L1\"", None),
            (
                "Thing name=\"watcher\"",
                Some("Blankevoort1991Ligament name=\"L1\"")
            ),
            ("Thing name=\"watcher2\"", Some("Thing name=\"watcher\"")),
        ]
    );
    assert!(out.contains(r#"<Thing name="L1">"#) && !out.contains("watcher"));
    assert_eq!(report.removed[0].line, 7);
}

#[test]
fn errors_name_the_file_the_component_and_the_line() {
    let p = Path::new("small.osim");
    let missing = edit_osim(SMALL, p, &[OsimEdit::Remove(ComponentRef::named("PCL"))])
        .unwrap_err()
        .to_string();
    assert!(
        missing.starts_with("small.osim:1:") && missing.contains("name=\"PCL\""),
        "{missing}"
    );
    let ambiguous = edit_osim(SMALL, p, &[OsimEdit::Remove(ComponentRef::named("L1"))])
        .unwrap_err()
        .to_string();
    assert!(
        ambiguous.starts_with("small.osim:7:")
            && ambiguous.contains("line 10")
            && ambiguous.contains("give the type"),
        "{ambiguous}"
    );
    let clash = edit_osim(
        SMALL,
        p,
        &[
            OsimEdit::Remove(ComponentRef::typed("Blankevoort1991Ligament", "L1")),
            OsimEdit::SetProperty {
                component: ComponentRef::typed("Blankevoort1991Ligament", "L1"),
                property: "linear_stiffness".into(),
                value: "2".into(),
            },
        ],
    )
    .unwrap_err()
    .to_string();
    assert!(
        clash.contains("small.osim:7:") && clash.contains("same part"),
        "{clash}"
    );
    let bad_xml = edit_osim(
        SMALL,
        p,
        &[OsimEdit::Add {
            set: "ForceSet".into(),
            xml: "<Thing name=\"x\">".into(),
        }],
    )
    .unwrap_err()
    .to_string();
    assert!(bad_xml.starts_with("small.osim:6:"), "{bad_xml}");
}

#[test]
fn a_missing_property_is_added_and_values_are_escaped() {
    let p = Path::new("small.osim");
    let (out, _) = edit_osim(
        SMALL,
        p,
        &[OsimEdit::SetProperty {
            component: ComponentRef::typed("Blankevoort1991Ligament", "L1"),
            property: "note".into(),
            value: "a < b & c".into(),
        }],
    )
    .unwrap();
    assert!(
        out.contains("<note>a &lt; b &amp; c</note></Blankevoort1991Ligament>"),
        "{out}"
    );
    let doc = roxmltree::Document::parse(&out).unwrap();
    let note = doc.descendants().find(|n| n.has_tag_name("note")).unwrap();
    assert_eq!(note.text(), Some("a < b & c"));
}

fn tempfile_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("arthro-osim-write-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A model of `n` ligaments and one watcher per `(watcher, ligament)` pair that names it in a
/// socket, with the indentation and line breaks of an OpenSim file.
fn generated(n: usize, watches: &[usize]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"40000\">\n\t<Model name=\"g\">\n\t\t<ForceSet name=\"forceset\">\n\t\t\t<objects>\n",
    );
    for i in 0..n {
        s += &format!(
            "\t\t\t\t<Blankevoort1991Ligament name=\"L{i}\">\n\t\t\t\t\t<linear_stiffness>{}</linear_stiffness>\n\t\t\t\t</Blankevoort1991Ligament>\n",
            100 + i
        );
    }
    for (k, &l) in watches.iter().enumerate() {
        s += &format!(
            "\t\t\t\t<Watcher name=\"W{k}\"><socket_force>/forceset/L{}</socket_force></Watcher>\n",
            l % n
        );
    }
    s + "\t\t\t</objects>\n\t\t</ForceSet>\n\t</Model>\n</OpenSimDocument>\n"
}

#[test]
fn removing_any_subset_keeps_the_rest_verbatim() {
    use proptest::prelude::*;
    let strategy = (1usize..8).prop_flat_map(|n| {
        (
            Just(n),
            proptest::collection::vec(0usize..8, 0..6),
            proptest::collection::vec(any::<bool>(), n),
        )
    });
    arthro_test_support::run_property(
        arthro_test_support::capped_config(4, 64),
        file!(),
        "removing_any_subset_keeps_the_rest_verbatim",
        strategy,
        |(n, watches, remove)| {
            let text = generated(n, &watches);
            let p = Path::new("g.osim");
            let edits: Vec<OsimEdit> = (0..n)
                .filter(|&i| remove[i])
                .map(|i| {
                    OsimEdit::Remove(ComponentRef::typed(
                        "Blankevoort1991Ligament",
                        format!("L{i}"),
                    ))
                })
                .collect();
            let (out, report) =
                edit_osim(&text, p, &edits).map_err(|e| TestCaseError::fail(e.to_string()))?;
            // The result is what generating without the removed components gives, byte for byte.
            let kept: Vec<usize> = (0..n).filter(|&i| !remove[i]).collect();
            let mut expected = String::from(
                "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"40000\">\n\t<Model name=\"g\">\n\t\t<ForceSet name=\"forceset\">\n\t\t\t<objects>\n",
            );
            for &i in &kept {
                expected += &format!(
                    "\t\t\t\t<Blankevoort1991Ligament name=\"L{i}\">\n\t\t\t\t\t<linear_stiffness>{}</linear_stiffness>\n\t\t\t\t</Blankevoort1991Ligament>\n",
                    100 + i
                );
            }
            let mut watchers_gone = 0;
            for (k, &l) in watches.iter().enumerate() {
                if remove[l % n] {
                    watchers_gone += 1;
                } else {
                    expected += &format!(
                        "\t\t\t\t<Watcher name=\"W{k}\"><socket_force>/forceset/L{}</socket_force></Watcher>\n",
                        l % n
                    );
                }
            }
            expected += "\t\t\t</objects>\n\t\t</ForceSet>\n\t</Model>\n</OpenSimDocument>\n";
            prop_assert_eq!(&out, &expected);
            prop_assert_eq!(report.removed.len(), edits.len() + watchers_gone);
            Ok(())
        },
    );
}
