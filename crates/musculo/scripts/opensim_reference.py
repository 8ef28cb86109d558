#!/usr/bin/env python3
"""Reference vectors of arthro-musculo from OpenSim 4.6 (PyPI `opensim==4.6`).

Writes small CSV files into `crates/musculo/reference/`:

- `lenhart2015_poses.csv`: 30 random poses (seeded) of the lenhart2015 model, one row per pose,
  one column per coordinate (radians, metres). Rotations are uniform over each coordinate's range
  (over [-pi, pi] where the range is wider); translations are uniform within +-5 mm of the
  default (+-1 m for the pelvis), inside the range, because the knee's and patella's +-0.2 m
  ranges would dislocate the joints.
- `lenhart2015_bodies.csv`: pose, body, origin (m) and rotation matrix (row-major) in ground.
- `lenhart2015_paths.csv`: pose, path, length (m), whether OpenSim wrapped it (a PathWrapPoint in
  the current path), and the moment arms (m) about the coordinates in `MOMENT_ARM_COORDS`.
- `lenhart2015_motion_types.csv`: each coordinate's motion type (1 rotational, 2 translational,
  3 coupled).
- `lenhart2015_id.csv`: OpenSim's InverseDynamicsTool on the walking trial (forces_to_exclude =
  All, 6 Hz low-pass, 1.26-2.32 s as the OpenSim-JAM settings), one row per frame.
- `lenhart2015_id_passive.csv`: the same with forces_to_exclude = Muscles (ligaments, springs and
  the reserve-free model's other passive forces applied).
- `functions.csv`: SimmSpline, LinearFunction and PolynomialFunction values and derivatives.
- `tiny_motion.mot`, `tiny_id.csv`: the tiny model's inverse dynamics over a sinusoidal motion.
- `tiny.osim` and `tiny_paths.csv`: a small model built here with the elements lenhart2015 lacks
  (PinJoint, PolynomialFunction in a CustomJoint, ConditionalPathPoint, MovingPathPoint,
  Thelen2003Muscle, CoordinateActuator, SpringGeneralizedForce), and its path lengths and
  moment arms at a sweep of poses.

The JAM-only components (Smith2018ArticularContactForce, Smith2018ContactMesh) are removed from a
temporary copy of the model before OpenSim loads it, as the model's README says.

Run: python3 crates/musculo/scripts/opensim_reference.py [path/to/shared/data/models/lenhart2015]
"""

import csv
import math
import os
import re
import sys
import tempfile

import numpy as np
import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "reference")
DATA = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "..", "..", "..", "shared", "data", "models", "lenhart2015")
SEED = 20261216
N_POSES = 30
MOMENT_ARM_COORDS = [
    "hip_flex_r", "hip_add_r", "hip_rot_r",
    "knee_flex_r", "knee_add_r", "knee_rot_r", "knee_tx_r", "knee_ty_r", "knee_tz_r",
    "pf_flex_r", "pf_rot_r", "pf_tilt_r", "pf_tx_r", "pf_ty_r", "pf_tz_r",
    "ankle_flex_r",
]


def fmt(v):
    """12 significant digits: far below the tolerances compared (1e-6 m on ~0.1-1 m)."""
    return "%.12g" % float(v)


def fmt_arm(v):
    """Moment arms to 1e-12 m absolute (the tolerance compared is 1e-3 m); exact zeros as 0."""
    return "0" if abs(v) < 1e-12 else "%.9g" % v


def core_model(tmp):
    text = open(os.path.join(DATA, "lenhart2015.osim")).read()
    text = re.sub(r"<Smith2018ArticularContactForce.*?</Smith2018ArticularContactForce>", "", text, flags=re.S)
    text = re.sub(r"<Smith2018ContactMesh.*?</Smith2018ContactMesh>", "", text, flags=re.S)
    path = os.path.join(tmp, "lenhart2015_core.osim")
    open(path, "w").write(text)
    return path


def geometry_path(force):
    for cls in (osim.PathActuator, osim.Blankevoort1991Ligament):
        f = cls.safeDownCast(force)
        if f is not None:
            return f.getGeometryPath()
    return None


def random_pose(rng, coords):
    q = []
    for c in coords:
        lo, hi = c.getRangeMin(), c.getRangeMax()
        if c.getMotionType() == osim.Coordinate.Translational:
            half = 1.0 if c.getName().startswith("pelvis") else 0.005
            d = c.getDefaultValue()
            v = rng.uniform(max(lo, d - half), min(hi, d + half))
        else:
            v = rng.uniform(max(lo, -math.pi), min(hi, math.pi))
        q.append(v)
    return q


def lenhart(tmp):
    model = osim.Model(core_model(tmp))
    state = model.initSystem()
    cs = model.getCoordinateSet()
    coords = [cs.get(i) for i in range(cs.getSize())]
    names = [c.getName() for c in coords]
    with open(os.path.join(OUT, "lenhart2015_motion_types.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["coordinate", "motion_type"])
        for c in coords:
            w.writerow([c.getName(), int(c.getMotionType())])
    paths = []
    fs = model.getForceSet()
    for i in range(fs.getSize()):
        gp = geometry_path(fs.get(i))
        if gp is not None:
            paths.append((fs.get(i).getName(), gp))
    arm_coords = [cs.get(n) for n in MOMENT_ARM_COORDS]
    rng = np.random.default_rng(SEED)
    poses = [random_pose(rng, coords) for _ in range(N_POSES)]
    bodies = model.getBodySet()
    with open(os.path.join(OUT, "lenhart2015_poses.csv"), "w", newline="") as fp, \
         open(os.path.join(OUT, "lenhart2015_bodies.csv"), "w", newline="") as fb, \
         open(os.path.join(OUT, "lenhart2015_paths.csv"), "w", newline="") as fl:
        wp, wb, wl = csv.writer(fp), csv.writer(fb), csv.writer(fl)
        wp.writerow(["pose"] + names)
        wb.writerow(["pose", "body", "x", "y", "z", "r00", "r01", "r02", "r10", "r11", "r12", "r20", "r21", "r22"])
        wl.writerow(["pose", "path", "length", "wrapped"] + MOMENT_ARM_COORDS)
        for k, q in enumerate(poses):
            for c, v in zip(coords, q):
                c.setValue(state, v, False)
            model.realizePosition(state)
            wp.writerow([k] + [fmt(c.getValue(state)) for c in coords])
            for b in range(bodies.getSize()):
                t = bodies.get(b).getTransformInGround(state)
                p, r = t.p(), t.R()
                wb.writerow([k, bodies.get(b).getName()] + [fmt(p.get(i)) for i in range(3)]
                            + [fmt(r.get(i, j)) for i in range(3) for j in range(3)])
            for name, gp in paths:
                length = gp.getLength(state)
                cp = gp.getCurrentPath(state)
                wrapped = any(cp.get(i).getConcreteClassName() == "PathWrapPoint" for i in range(cp.getSize()))
                arms = [gp.computeMomentArm(state, c) for c in arm_coords]
                wl.writerow([k, name, fmt(length), int(wrapped)] + [fmt_arm(a) for a in arms])
    return model


def inverse_dynamics(tmp, exclude="All", out_name="lenhart2015_id.csv"):
    model_path = core_model(tmp)
    ext = open(os.path.join(DATA, "motion_data", "overground_17_ext_loads.xml")).read()
    ext = ext.replace("<datafile>overground_17_grf.mot</datafile>",
                      "<datafile>%s</datafile>" % os.path.join(os.path.abspath(DATA), "motion_data", "overground_17_grf.mot"))
    ext_path = os.path.join(tmp, "ext_loads.xml")
    open(ext_path, "w").write(ext)
    tool = osim.InverseDynamicsTool()
    model = osim.Model(model_path)
    tool.setModel(model)
    tool.setCoordinatesFileName(os.path.join(os.path.abspath(DATA), "motion_data", "overground_17_ik.mot"))
    tool.setExternalLoadsFileName(ext_path)
    tool.setLowpassCutoffFrequency(6.0)
    tool.setStartTime(1.26)
    tool.setEndTime(2.32)
    excl = osim.ArrayStr()
    excl.append(exclude)
    tool.setExcludedForces(excl)
    tool.setResultsDir(tmp)
    tool.setOutputGenForceFileName("id.sto")
    tool.run()
    table = osim.TimeSeriesTable(os.path.join(tmp, "id.sto"))
    labels = list(table.getColumnLabels())
    times = list(table.getIndependentColumn())
    with open(os.path.join(OUT, out_name), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + labels)
        for i, t in enumerate(times):
            row = table.getRowAtIndex(i)
            w.writerow([fmt(t)] + ["%.9g" % row[j] for j in range(len(labels))])


def functions():
    x = [-0.174533, 0, 0.174533, 0.349066, 0.523599, 0.698132, 0.872665, 1.0472, 1.22173, 1.39626, 1.5708,
         1.74533, 1.91986, 2.0944]
    y = [0.00498946, 0, -0.00605681, -0.0127056, -0.0193932, -0.025694, -0.0313393, -0.0362355, -0.0404783,
         -0.044365, -0.0484046, -0.0533308, -0.0601155, -0.0699935]
    specs = []
    s = osim.SimmSpline()
    for a, b in zip(x, y):
        s.addPoint(a, b)
    specs.append(("simm14", s))
    s3 = osim.SimmSpline()
    for a, b in [(0.0, 1.0), (0.5, -0.3), (1.5, 0.4)]:
        s3.addPoint(a, b)
    specs.append(("simm3", s3))
    specs.append(("linear", osim.LinearFunction(-1.5, 0.25)))
    specs.append(("poly", osim.PolynomialFunction(osim.Vector([0.3, -1.0, 2.0, 0.5]))))
    xs = [-0.5, -0.174533, -0.1, 0.0, 0.05, 0.3, 0.7, 1.0472, 1.3, 2.0, 2.0944, 2.5]
    with open(os.path.join(OUT, "functions.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["function", "x", "value", "d1", "d2"])
        for name, fn in specs:
            for v in xs:
                arg = osim.Vector(1, v)
                d1 = fn.calcDerivative(osim.StdVectorInt([0]), arg)
                d2 = fn.calcDerivative(osim.StdVectorInt([0, 0]), arg)
                w.writerow([name, fmt(v), fmt(fn.calcValue(arg)), fmt(d1), fmt(d2)])


TINY = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
<Model name="tiny">
  <gravity>0 -9.80665 0</gravity>
  <BodySet><objects>
    <Body name="upper"><mass>2</mass><mass_center>0 -0.15 0</mass_center>
      <inertia>0.02 0.003 0.02 0 0 0</inertia></Body>
    <Body name="fore"><mass>1</mass><mass_center>0.01 -0.12 0.005</mass_center>
      <inertia>0.01 0.002 0.011 0.001 0 0</inertia></Body>
  </objects></BodySet>
  <JointSet><objects>
    <PinJoint name="shoulder">
      <socket_parent_frame>ground_offset</socket_parent_frame>
      <socket_child_frame>/bodyset/upper</socket_child_frame>
      <coordinates><Coordinate name="sh"><range>-2 2</range><clamped>false</clamped></Coordinate></coordinates>
      <frames><PhysicalOffsetFrame name="ground_offset"><socket_parent>/ground</socket_parent>
        <translation>0 1 0</translation><orientation>0.1 0 0.2</orientation></PhysicalOffsetFrame></frames>
    </PinJoint>
    <CustomJoint name="elbow_joint">
      <socket_parent_frame>upper_offset</socket_parent_frame>
      <socket_child_frame>fore_offset</socket_child_frame>
      <coordinates><Coordinate name="elbow"><range>0 2.4</range><clamped>false</clamped></Coordinate></coordinates>
      <frames>
        <PhysicalOffsetFrame name="upper_offset"><socket_parent>/bodyset/upper</socket_parent>
          <translation>0 -0.3 0</translation><orientation>0 0 0.1</orientation></PhysicalOffsetFrame>
        <PhysicalOffsetFrame name="fore_offset"><socket_parent>/bodyset/fore</socket_parent>
          <translation>0 0.02 0</translation><orientation>0.05 -0.1 0</orientation></PhysicalOffsetFrame>
      </frames>
      <SpatialTransform>
        <TransformAxis name="rotation1"><coordinates>elbow</coordinates><axis>0.1 0.2 1</axis>
          <LinearFunction name="function"><coefficients>1 0</coefficients></LinearFunction></TransformAxis>
        <TransformAxis name="rotation2"><coordinates>elbow</coordinates><axis>1 0 0</axis>
          <PolynomialFunction name="function"><coefficients>0.05 -0.1 0.02</coefficients></PolynomialFunction></TransformAxis>
        <TransformAxis name="rotation3"><axis>0 1 0</axis>
          <Constant name="function"><value>0.03</value></Constant></TransformAxis>
        <TransformAxis name="translation1"><coordinates>elbow</coordinates><axis>1 0 0</axis>
          <MultiplierFunction name="function"><function><PolynomialFunction name="function">
            <coefficients>0.01 0</coefficients></PolynomialFunction></function><scale>1.5</scale></MultiplierFunction></TransformAxis>
        <TransformAxis name="translation2"><axis>0 1 0</axis>
          <Constant name="function"><value>0</value></Constant></TransformAxis>
        <TransformAxis name="translation3"><axis>0 0 1</axis>
          <Constant name="function"><value>0.002</value></Constant></TransformAxis>
      </SpatialTransform>
    </CustomJoint>
  </objects></JointSet>
  <ForceSet><objects>
    <Thelen2003Muscle name="biceps">
      <GeometryPath name="geometrypath"><PathPointSet><objects>
        <PathPoint name="o"><socket_parent_frame>/bodyset/upper</socket_parent_frame>
          <location>0.02 -0.05 0.01</location></PathPoint>
        <ConditionalPathPoint name="cond"><socket_parent_frame>/bodyset/upper</socket_parent_frame>
          <location>0.035 -0.28 0</location><range>1 2.4</range>
          <socket_coordinate>/jointset/elbow_joint/elbow</socket_coordinate></ConditionalPathPoint>
        <MovingPathPoint name="moving"><socket_parent_frame>/bodyset/fore</socket_parent_frame>
          <location>0 0 0</location>
          <x_location><SimmSpline name="x_location"><x>0 0.8 1.6 2.4</x><y>0.02 0.025 0.03 0.028</y></SimmSpline></x_location>
          <y_location><LinearFunction name="y_location"><coefficients>-0.01 -0.05</coefficients></LinearFunction></y_location>
          <z_location><Constant name="z_location"><value>0.004</value></Constant></z_location>
          <socket_x_coordinate>/jointset/elbow_joint/elbow</socket_x_coordinate>
          <socket_y_coordinate>/jointset/elbow_joint/elbow</socket_y_coordinate>
          <socket_z_coordinate>/jointset/elbow_joint/elbow</socket_z_coordinate></MovingPathPoint>
      </objects></PathPointSet></GeometryPath>
      <max_isometric_force>300</max_isometric_force><optimal_fiber_length>0.12</optimal_fiber_length>
      <tendon_slack_length>0.2</tendon_slack_length><pennation_angle_at_optimal>0.1</pennation_angle_at_optimal>
    </Thelen2003Muscle>
    <CoordinateActuator name="elbow_reserve"><coordinate>elbow</coordinate><optimal_force>50</optimal_force></CoordinateActuator>
    <SpringGeneralizedForce name="elbow_spring"><coordinate>elbow</coordinate><stiffness>3</stiffness>
      <rest_length>0.5</rest_length><viscosity>0.2</viscosity></SpringGeneralizedForce>
  </objects></ForceSet>
</Model>
</OpenSimDocument>
"""


def tiny():
    """A two-segment arm with the elements lenhart2015 lacks, written here, loaded by OpenSim."""
    path = os.path.join(OUT, "tiny.osim")
    open(path, "w").write(TINY)
    m = osim.Model(path)
    mus = m.getMuscles().get("biceps")
    state = m.initSystem()
    sh, el = m.getCoordinateSet().get("sh"), m.getCoordinateSet().get("elbow")
    gp = mus.getGeometryPath()
    with open(os.path.join(OUT, "tiny_paths.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["sh", "elbow", "length", "arm_sh", "arm_elbow", "fore_x", "fore_y", "fore_z"])
        for a in np.linspace(-1.5, 1.5, 4):
            for b in np.linspace(0.1, 2.3, 9):
                sh.setValue(state, a, False)
                el.setValue(state, b, False)
                m.realizePosition(state)
                p = m.getBodySet().get("fore").getTransformInGround(state).p()
                w.writerow([fmt(a), fmt(b), fmt(gp.getLength(state)), fmt(gp.computeMomentArm(state, sh)),
                            fmt(gp.computeMomentArm(state, el)), fmt(p.get(0)), fmt(p.get(1)), fmt(p.get(2))])


def tiny_id():
    """InverseDynamicsTool on the tiny model: sinusoidal motion at 200 Hz, no filter, no loads."""
    mot = os.path.join(OUT, "tiny_motion.mot")
    with open(mot, "w") as f:
        f.write("tiny_motion\nversion=1\nnRows=201\nnColumns=3\ninDegrees=no\nendheader\n")
        f.write("time\tsh\telbow\n")
        for i in range(201):
            t = i * 0.005
            f.write("%.6f\t%.12g\t%.12g\n" % (t, 0.3 * math.sin(2 * math.pi * t), 1.0 + 0.5 * math.sin(3 * math.pi * t)))
    with tempfile.TemporaryDirectory() as tmp:
        tool = osim.InverseDynamicsTool()
        model = osim.Model(os.path.join(OUT, "tiny.osim"))  # kept alive while the tool runs
        tool.setModel(model)
        tool.setCoordinatesFileName(mot)
        tool.setLowpassCutoffFrequency(-1)
        tool.setStartTime(0.1)
        tool.setEndTime(0.9)
        excl = osim.ArrayStr()
        excl.append("All")
        tool.setExcludedForces(excl)
        tool.setResultsDir(tmp)
        tool.setOutputGenForceFileName("id.sto")
        tool.run()
        table = osim.TimeSeriesTable(os.path.join(tmp, "id.sto"))
        labels = list(table.getColumnLabels())
        with open(os.path.join(OUT, "tiny_id.csv"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time"] + labels)
            for i, t in enumerate(table.getIndependentColumn()):
                row = table.getRowAtIndex(i)
                w.writerow([fmt(t)] + [fmt(row[j]) for j in range(len(labels))])


def main():
    os.makedirs(OUT, exist_ok=True)
    print("OpenSim", osim.GetVersionAndDate())
    functions()
    if os.environ.get("TINY", "1") == "1":
        tiny()
        tiny_id()
    with tempfile.TemporaryDirectory() as tmp:
        lenhart(tmp)
        inverse_dynamics(tmp)
        inverse_dynamics(tmp, "Muscles", "lenhart2015_id_passive.csv")


if __name__ == "__main__":
    main()
