//! The `COMAKTool` settings reader on the walking example's shipped `comak_settings.xml` (the
//! project copy, unchanged from OpenSim-JAM) and on small files for defaults and errors.

use std::path::{Path, PathBuf};

use arthro_musculo::comak_settings::ComakSettings;
use arthro_musculo::{Function, MusculoError};

fn shipped() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data/lenhart2015/comak_inputs/comak_settings.xml")
}

#[test]
fn the_shipped_walking_settings() {
    let s = ComakSettings::read(shipped()).unwrap();
    let dir = shipped().parent().unwrap().to_path_buf();
    // Relative paths are relative to the settings file (they point into OpenSim-JAM's tree).
    assert_eq!(
        s.model_file,
        dir.join("../../../models/lenhart2015/lenhart2015.osim")
    );
    assert_eq!(
        s.coordinates_file,
        dir.join("../results/comak-inverse-kinematics/overground_17_ik.mot")
    );
    assert_eq!(
        s.external_loads_file.as_deref(),
        Some(
            dir.join("../../../models/lenhart2015/motion_data/overground_17_ext_loads.xml")
                .as_path()
        )
    );
    assert_eq!(s.results_directory, dir.join("../results/comak/"));
    assert_eq!(s.results_prefix, "walking");
    assert!(!s.replace_force_set);
    assert_eq!(
        s.force_set_file.as_deref(),
        Some(
            dir.join("../../../models/lenhart2015/lenhart2015_reserve_actuators.xml")
                .as_path()
        )
    );
    assert_eq!((s.start_time, s.stop_time), (1.21, 2.32));
    assert_eq!(s.time_step, Some(0.01));
    assert_eq!(s.lowpass_filter_frequency, Some(6.0));
    assert!(!s.print_processed_input_kinematics);
    assert_eq!(
        s.primary_coordinates,
        [
            "hip_flex_r",
            "hip_add_r",
            "hip_rot_r",
            "knee_flex_r",
            "ankle_flex_r"
        ]
    );
    assert_eq!(s.prescribed_coordinates.len(), 36);
    assert_eq!(s.prescribed_coordinates[0], "pelvis_tx");
    assert_eq!(s.prescribed_coordinates[35], "wrist_flex_l");
    let names: Vec<&str> = s
        .secondary_coordinates
        .iter()
        .map(|c| c.coordinate.as_str())
        .collect();
    assert_eq!(
        names,
        [
            "knee_add_r",
            "knee_rot_r",
            "knee_tx_r",
            "knee_ty_r",
            "knee_tz_r",
            "pf_flex_r",
            "pf_rot_r",
            "pf_tilt_r",
            "pf_tx_r",
            "pf_ty_r",
            "pf_tz_r"
        ]
    );
    let damping: Vec<f64> = s
        .secondary_coordinates
        .iter()
        .map(|c| c.comak_damping)
        .collect();
    assert_eq!(
        damping,
        [
            5.0, 5.0, 200.0, 200.0, 200.0, 0.1, 2.0, 2.0, 30.0, 30.0, 30.0
        ]
    );
    assert!(s.secondary_coordinates.iter().all(|c| c.max_change == 0.05));
    // The path keeps the file's trailing space trimmed off only in the name.
    assert_eq!(
        s.secondary("knee_ty_r").unwrap().path.trim(),
        "/jointset/knee_r/knee_ty_r"
    );
    assert!(s.settle.at_start);
    assert_eq!(s.settle.threshold, 1e-4);
    assert_eq!(s.settle.accuracy, 1e-5);
    assert_eq!(s.settle.internal_step_limit, Some(50000));
    assert!(s.settle.print_results);
    assert_eq!(
        s.settle.results_directory,
        Some(dir.join("../results/comak"))
    );
    assert_eq!(s.settle.results_prefix, "walking_settle_sim");
    assert_eq!(s.max_iterations, 25);
    assert_eq!(s.udot_tolerance, 1.0);
    assert_eq!(s.udot_worse_case_tolerance, 50.0);
    assert_eq!(s.unit_udot_epsilon, 1e-8);
    assert_eq!(s.contact_energy_weight, 0.0);
    assert!(s.cost_parameters.is_empty());
    assert!(!s.use_visualizer);
    assert_eq!(s.verbose, 0);
    assert!(s.not_understood.is_empty(), "{:?}", s.not_understood);
}

const MINIMAL: &str = r#"<?xml version="1.0"?>
<OpenSimDocument Version="40000"><COMAKTool>
  <model_file>/abs/model.osim</model_file>
  <coordinates_file>ik.mot</coordinates_file>
  <start_time>0</start_time>
  <stop_time>1</stop_time>
  XTRA
</COMAKTool></OpenSimDocument>"#;

fn parse(extra: &str) -> Result<ComakSettings, MusculoError> {
    ComakSettings::parse(
        &MINIMAL.replace("XTRA", extra),
        Path::new("/setup/comak.xml"),
    )
}

#[test]
fn defaults_are_opensim_jam_s() {
    let s = parse("").unwrap();
    assert_eq!(s.model_file, Path::new("/abs/model.osim"));
    assert_eq!(s.coordinates_file, Path::new("/setup/ik.mot"));
    assert_eq!(s.results_directory, Path::new("/setup"));
    assert_eq!(s.external_loads_file, None);
    assert_eq!(s.time_step, None);
    assert_eq!(s.lowpass_filter_frequency, None);
    assert!(s.settle.at_start);
    assert_eq!(s.settle.threshold, 1e-5);
    assert_eq!(s.settle.accuracy, 1e-6);
    assert_eq!(s.settle.internal_step_limit, None);
    assert_eq!(
        (
            s.max_iterations,
            s.udot_tolerance,
            s.udot_worse_case_tolerance
        ),
        (25, 1.0, 50.0)
    );
    assert_eq!(s.unit_udot_epsilon, 1e-8);
}

#[test]
fn cost_parameters_secondary_defaults_and_unknown_elements() {
    let s = parse(
        r#"<COMAKSecondaryCoordinateSet><objects>
             <COMAKSecondaryCoordinate name="a"><coordinate>/jointset/knee_r/knee_add_r</coordinate></COMAKSecondaryCoordinate>
           </objects></COMAKSecondaryCoordinateSet>
           <COMAKCostFunctionParameterSet><objects>
             <COMAKCostFunctionParameter name="vasmed">
               <actuator>/forceset/vasmed_r</actuator>
               <weight><Constant><value>2.5</value></Constant></weight>
             </COMAKCostFunctionParameter>
             <COMAKCostFunctionParameter name="semimem">
               <actuator>/forceset/semimem_r</actuator>
               <desired_activation><LinearFunction><coefficients>0.1 0.2</coefficients></LinearFunction></desired_activation>
             </COMAKCostFunctionParameter>
           </objects></COMAKCostFunctionParameterSet>
           <AnalysisSet><objects><JointMechanicsAnalysis name="jm"/></objects></AnalysisSet>
           <some_new_property>1</some_new_property>"#,
    )
    .unwrap();
    let c = &s.secondary_coordinates[0];
    assert_eq!(
        (c.coordinate.as_str(), c.comak_damping, c.max_change),
        ("knee_add_r", 1.0, 0.05)
    );
    assert_eq!(s.cost_parameters.len(), 2);
    let v = &s.cost_parameters[0];
    assert_eq!(v.actuator, "/forceset/vasmed_r");
    assert_eq!(v.weight, Function::Constant(2.5));
    assert_eq!(v.desired_activation, Function::Constant(0.0));
    let m = &s.cost_parameters[1];
    assert_eq!(m.weight, Function::Constant(1.0));
    assert!((m.desired_activation.value(2.0) - 0.4).abs() < 1e-15);
    let listed: Vec<&str> = s.not_understood.iter().map(|(e, _)| e.as_str()).collect();
    assert_eq!(
        listed,
        ["some_new_property", "AnalysisSet/JointMechanicsAnalysis"]
    );
}

fn element_error(e: MusculoError) -> (u32, String, String) {
    match e {
        MusculoError::Element {
            line,
            element,
            message,
            ..
        } => (line, element, message),
        other => panic!("expected an element error, got {other}"),
    }
}

#[test]
fn errors_name_the_element_and_line() {
    let (line, element, message) = element_error(
        ComakSettings::parse(
            "<OpenSimDocument>\n<COMAKTool>\n<start_time>0</start_time><stop_time>1</stop_time>\n</COMAKTool></OpenSimDocument>",
            Path::new("c.xml"),
        )
        .unwrap_err(),
    );
    assert_eq!((line, element.as_str()), (2, "COMAKTool"));
    assert!(message.contains("model_file"), "{message}");
    let (line, element, message) = element_error(parse("<time_step>fast</time_step>").unwrap_err());
    assert_eq!((line, element.as_str()), (7, "time_step"));
    assert!(message.contains("fast"));
    let (_, element, _) = element_error(parse("<max_iterations>-3</max_iterations>").unwrap_err());
    assert_eq!(element, "max_iterations");
    let (_, element, _) = element_error(parse("<time_step>0</time_step>").unwrap_err());
    assert_eq!(element, "time_step");
    let (_, element, message) = element_error(
        parse(
            r#"<COMAKSecondaryCoordinateSet><objects><COMAKSecondaryCoordinate name="x"/></objects></COMAKSecondaryCoordinateSet>"#,
        )
        .unwrap_err(),
    );
    assert_eq!(element, "COMAKSecondaryCoordinate name=\"x\"");
    assert!(message.contains("coordinate"));
    let (_, element, _) =
        element_error(parse("<use_visualizer>maybe</use_visualizer>").unwrap_err());
    assert_eq!(element, "use_visualizer");
    assert!(matches!(
        ComakSettings::parse("<COMAKTool>", Path::new("c.xml")),
        Err(MusculoError::Xml { .. })
    ));
    assert!(matches!(
        ComakSettings::read("/nonexistent/comak.xml"),
        Err(MusculoError::Io { .. })
    ));
}

/// The project's walking settings (`data/lenhart2015/walking_comak_settings.xml`, the shipped
/// file with its paths pointed at the project copy): every file it names exists and reads, and
/// every coordinate it lists is one of the model's, each in one role.
#[test]
fn the_project_walking_settings_name_files_that_read() {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data/lenhart2015/walking_comak_settings.xml");
    let s = ComakSettings::read(&file).unwrap();
    let shipped = ComakSettings::read(shipped()).unwrap();
    assert_eq!(s.secondary_coordinates, shipped.secondary_coordinates);
    assert_eq!(s.primary_coordinates, shipped.primary_coordinates);
    assert_eq!(s.prescribed_coordinates, shipped.prescribed_coordinates);
    let model = arthro_musculo::read_model(&s.model_file).unwrap();
    let traj =
        arthro_musculo::motion::CoordinateTrajectory::read(&model, &s.coordinates_file).unwrap();
    assert!(traj.time[0] <= s.start_time && *traj.time.last().unwrap() >= s.stop_time);
    arthro_musculo::external_loads::ExternalLoads::read(
        &model,
        s.external_loads_file.as_ref().unwrap(),
    )
    .unwrap();
    assert!(s.force_set_file.as_ref().unwrap().exists());
    let mut role = vec![0; model.coordinates.len()];
    let all = s
        .prescribed_coordinates
        .iter()
        .chain(&s.primary_coordinates)
        .chain(s.secondary_coordinates.iter().map(|c| &c.coordinate));
    for name in all {
        let i = model
            .coordinate_index(name)
            .unwrap_or_else(|| panic!("{name} is not a coordinate of the model"));
        role[i] += 1;
    }
    assert!(role.iter().all(|&r| r <= 1));
    assert_eq!(role.iter().sum::<usize>(), 36 + 5 + 11);
}
