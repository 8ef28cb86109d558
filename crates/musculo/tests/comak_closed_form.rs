//! The COMAK solver on a problem with a closed-form solution, written here from the geometry
//! by hand (not from the solver's code):
//!
//! - an arm on a pin joint (`flex`, primary, held at 90 deg) with 1 kg at 0.2 m from the axis,
//!   three straight muscles (two flexors with moment arms `|P x A| / L`, one extensor) and a
//!   reserve: COMAK's cost `1e6 V_m a_m^2 + 1000 u^2` subject to `sum a F r + u = m g x`
//!   gives, by Lagrange, `a_m = mu F_m r_m / (2 w_m)`, `u = mu / 2000`, the extensor at its
//!   lower bound 0;
//! - a slider (`slide`, secondary) of 2 kg on a spring of 1000 N/m along y: the static
//!   equilibrium `y = y0 - m g / k` (the settle step) and, since its reserve costs and the
//!   slider does not, a zero reserve there.

use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem};
use arthro_musculo::comak_settings::ComakSettings;

const MODEL: &str = r#"<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><Model name="arm">
  <gravity>0 -9.80665 0</gravity>
  <BodySet><objects>
    <Body name="arm"><mass>1</mass><mass_center>0 -0.2 0</mass_center>
      <inertia>0 0 0 0 0 0</inertia></Body>
    <Body name="slider"><mass>2</mass><mass_center>0 0 0</mass_center>
      <inertia>0 0 0 0 0 0</inertia></Body>
  </objects></BodySet>
  <JointSet><objects>
    <PinJoint name="elbow">
      <socket_parent_frame>/ground</socket_parent_frame>
      <socket_child_frame>/bodyset/arm</socket_child_frame>
      <coordinates><Coordinate name="flex"><range>-3 3</range></Coordinate></coordinates>
    </PinJoint>
    <CustomJoint name="rail">
      <socket_parent_frame>/ground</socket_parent_frame>
      <socket_child_frame>/bodyset/slider</socket_child_frame>
      <coordinates><Coordinate name="slide"><range>-1 1</range></Coordinate></coordinates>
      <SpatialTransform>
        <TransformAxis name="rotation1"><axis>1 0 0</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
        <TransformAxis name="rotation2"><axis>0 1 0</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
        <TransformAxis name="rotation3"><axis>0 0 1</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
        <TransformAxis name="translation1"><axis>1 0 0</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
        <TransformAxis name="translation2"><coordinates>slide</coordinates><axis>0 1 0</axis>
          <LinearFunction name="function"><coefficients>1 0</coefficients></LinearFunction></TransformAxis>
        <TransformAxis name="translation3"><axis>0 0 1</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
      </SpatialTransform>
    </CustomJoint>
  </objects></JointSet>
  <ForceSet><objects>
    MUSCLES
    <SpringGeneralizedForce name="rail_spring"><coordinate>slide</coordinate><stiffness>1000</stiffness>
      <rest_length>0.1</rest_length><viscosity>0</viscosity></SpringGeneralizedForce>
  </objects></ForceSet>
</Model></OpenSimDocument>"#;

/// (name, ground point y, arm point y, F_max, optimal fibre length)
const MUSCLES: [(&str, f64, f64, f64, f64); 3] = [
    ("flexor1", 0.3, -0.1, 100.0, 0.1),
    ("flexor2", 0.2, -0.05, 200.0, 0.1),
    ("extensor", -0.3, -0.1, 150.0, 0.1),
];

fn muscle_xml(name: &str, gy: f64, ay: f64, f: f64, l: f64) -> String {
    format!(
        r#"<Thelen2003Muscle name="{name}">
      <GeometryPath name="geometrypath"><PathPointSet><objects>
        <PathPoint name="o"><socket_parent_frame>/ground</socket_parent_frame><location>0 {gy} 0</location></PathPoint>
        <PathPoint name="i"><socket_parent_frame>/bodyset/arm</socket_parent_frame><location>0 {ay} 0</location></PathPoint>
      </objects></PathPointSet></GeometryPath>
      <max_isometric_force>{f}</max_isometric_force><optimal_fiber_length>{l}</optimal_fiber_length>
      <tendon_slack_length>0.1</tendon_slack_length><pennation_angle_at_optimal>0</pennation_angle_at_optimal>
    </Thelen2003Muscle>"#
    )
}

const RESERVES: &str = r#"<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><ForceSet name="reserves"><objects>
  <CoordinateActuator name="flex_reserve"><coordinate>flex</coordinate><optimal_force>1</optimal_force>
    <min_control>-Inf</min_control><max_control>Inf</max_control></CoordinateActuator>
  <CoordinateActuator name="slide_reserve"><coordinate>slide</coordinate><optimal_force>1</optimal_force>
    <min_control>-Inf</min_control><max_control>Inf</max_control></CoordinateActuator>
</objects></ForceSet></OpenSimDocument>"#;

const SETTINGS: &str = r#"<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><COMAKTool>
  <model_file>arm.osim</model_file>
  <coordinates_file>arm.mot</coordinates_file>
  <results_directory>results</results_directory>
  <force_set_file>reserves.xml</force_set_file>
  <start_time>0.02</start_time><stop_time>0.06</stop_time>
  <time_step>-1</time_step><lowpass_filter_frequency>-1</lowpass_filter_frequency>
  <prescribed_coordinates></prescribed_coordinates>
  <primary_coordinates>/jointset/elbow/flex</primary_coordinates>
  <COMAKSecondaryCoordinateSet><objects>
    <COMAKSecondaryCoordinate name="slide"><coordinate>/jointset/rail/slide</coordinate>
      <comak_damping>10</comak_damping><max_change>0.05</max_change></COMAKSecondaryCoordinate>
  </objects></COMAKSecondaryCoordinateSet>
  <settle_secondary_coordinates_at_start>true</settle_secondary_coordinates_at_start>
  <settle_threshold>1e-9</settle_threshold>
</COMAKTool></OpenSimDocument>"#;

#[test]
fn static_optimisation_and_spring_equilibrium_in_closed_form() {
    let dir = std::env::temp_dir().join(format!("arthro-comak-closed-form-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let muscles: String = MUSCLES
        .iter()
        .map(|m| muscle_xml(m.0, m.1, m.2, m.3, m.4))
        .collect();
    std::fs::write(dir.join("arm.osim"), MODEL.replace("MUSCLES", &muscles)).unwrap();
    std::fs::write(dir.join("reserves.xml"), RESERVES).unwrap();
    let mut mot = String::from(
        "Coordinates\nversion=1\nnRows=9\nnColumns=3\ninDegrees=yes\nendheader\ntime\tflex\tslide\n",
    );
    for k in 0..9 {
        mot.push_str(&format!("{:.2}\t90\t0\n", k as f64 * 0.01));
    }
    std::fs::write(dir.join("arm.mot"), mot).unwrap();
    std::fs::write(dir.join("comak.xml"), SETTINGS).unwrap();

    let settings = ComakSettings::read(dir.join("comak.xml")).unwrap();
    let inputs = ComakInputs::read(&settings).unwrap();
    let mut problem =
        ComakProblem::new(&inputs, &settings, ComakOptions::from_settings(&settings)).unwrap();
    let (settle, frames) = problem.run(|_, _, _| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();

    // The slider: y = y0 - m g / k.
    let g = 9.80665;
    let y = 0.1 - 2.0 * g / 1000.0;
    let settle = settle.unwrap();
    assert!(settle.converged);
    assert!((settle.secondary[0] - y).abs() < 1e-9, "{settle:?}");

    // The arm at 90 deg: the centre of mass at x = 0.2 m, each muscle inserting at x = -ay on
    // the arm from (0, gy): L = sqrt(ay^2 + gy^2), moment arm |gy ay| / L with the sign of
    // -gy ay (flexors positive).
    let tau = 1.0 * g * 0.2;
    let vmax = MUSCLES.iter().map(|m| m.3 * m.4).fold(0.0, f64::max);
    let arms: Vec<f64> = MUSCLES
        .iter()
        .map(|&(_, gy, ay, _, _)| -gy * ay / (gy * gy + ay * ay).sqrt())
        .collect();
    let w: Vec<f64> = MUSCLES.iter().map(|m| 1e6 * m.3 * m.4 / vmax).collect();
    // Only the flexors are off their bound: mu (sum_flexors F^2 r^2 / 2w + 1/2000) = tau.
    let denom: f64 = (0..2)
        .map(|m| (MUSCLES[m].3 * arms[m]).powi(2) / (2.0 * w[m]))
        .sum::<f64>()
        + 1.0 / 2000.0;
    let mu = tau / denom;
    let names = problem.muscle_names();
    assert_eq!(names, ["flexor1", "flexor2", "extensor"]);
    let reserves = problem.reserve_names();
    let flex_r = reserves.iter().position(|n| n == "flex_reserve").unwrap();
    let slide_r = reserves.iter().position(|n| n == "slide_reserve").unwrap();
    assert_eq!(frames.len(), 5);
    for f in &frames {
        assert!(f.converged, "{f:?}");
        for m in 0..2 {
            let a = mu * MUSCLES[m].3 * arms[m] / (2.0 * w[m]);
            assert!(
                (f.activations[m] - a).abs() < 1e-9,
                "{}: {} vs {a}",
                names[m],
                f.activations[m]
            );
        }
        assert!(
            f.activations[2].abs() < 1e-12,
            "extensor {}",
            f.activations[2]
        );
        assert!(
            (f.reserve_controls[flex_r] - mu / 2000.0).abs() < 1e-6,
            "{f:?}"
        );
        assert!(f.reserve_controls[slide_r].abs() < 1e-6, "{f:?}");
        assert!((f.q[1] - y).abs() < 1e-9);
    }
}
