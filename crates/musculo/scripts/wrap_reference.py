"""Reference vectors for arthro-musculo's wrapping geometry, from OpenSim 4.6.

For each case the script builds a tiny model with the OpenSim API: one wrap object
(WrapCylinder, WrapEllipsoid or WrapSphere) fixed to ground with a random
`xyz_body_rotation` and `translation` and a random `quadrant`, and a PathSpring whose
GeometryPath has two PathPoints on ground and one PathWrap over the object. It writes
what OpenSim computes: the path length, whether the wrap is active, the tangent points
and the length of the wrapped part on the surface.

Points are drawn in the wrap object's frame (so that most lines pass near the object and
some miss it or start inside it), mapped to ground with the object's pose, and both the
ground and the wrap-frame coordinates are written. Tangent points are written in the wrap
frame.

Run from the repository root (needs `pip install opensim==4.6 numpy`):

    python3 crates/musculo/scripts/wrap_reference.py

It rewrites crates/musculo/reference/wrap_{cylinder,ellipsoid,sphere}.csv and
wrap_cylinder_two_wraps.csv (the same kind of cases with a second, never engaging PathWrap on
the path, which changes how OpenSim settles the cylinder's tangent points), and wrap_*_moment_arms.csv: paths from ground over the object
to a body on a PinJoint, with OpenSim's length and moment arm about the pin.
"""

import csv
import math
import os

import numpy as np
import opensim as osim

SEED = 20261216
N_CASES = {"cylinder": 240, "ellipsoid": 160, "sphere": 160}
QUADRANTS = ["all", "all", "all", "+x", "-x", "+y", "-y", "+z", "-z"]
OUT_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "reference")


def body_fixed_xyz(angles):
    """SimTK Rotation::setRotationToBodyFixedXYZ: R = Rx(a) Ry(b) Rz(c)."""
    a, b, c = angles
    rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    rz = np.array([[math.cos(c), -math.sin(c), 0], [math.sin(c), math.cos(c), 0], [0, 0, 1]])
    return rx @ ry @ rz


def unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def surface_point(kind, dims, direction):
    """A point of the surface along `direction` from the centre (from the axis: cylinder)."""
    if kind == "ellipsoid":
        return direction / np.linalg.norm(direction / np.asarray(dims))
    if kind == "cylinder":
        radial = np.array([direction[0], direction[1], 0.0])
        return radial / np.linalg.norm(radial) * dims[0] + np.array([0.0, 0.0, direction[2]])
    return direction / np.linalg.norm(direction) * dims[0]


def sample_points(rng, scale, kind, quadrant, dims):
    """Two points in the wrap frame: mostly on opposite sides of the object."""
    u = rng.random()
    if u > 0.85:
        # edge cases: an end point just off the surface, or a line that barely enters it
        d1 = unit(rng)
        d2 = -d1 + 0.8 * unit(rng)
        if rng.random() < 0.5:
            p1 = surface_point(kind, dims, d1) * (1.0 + rng.uniform(0.002, 0.05))
            p2 = d2 / np.linalg.norm(d2) * scale * rng.uniform(1.5, 4.0)
        else:
            n = unit(rng)
            along = unit(rng)
            along -= n * (n @ along)
            along /= np.linalg.norm(along)
            rim = surface_point(kind, dims, n) * (1.0 - rng.uniform(0.0, 0.02))
            p1 = rim - along * scale * rng.uniform(1.5, 4.0)
            p2 = rim + along * scale * rng.uniform(1.5, 4.0)
        return p1, p2
    if quadrant != "all" and u < 0.3:
        # both points on the inactive side, the line through or near the object: the path
        # must go round the active side, often the far way
        axis = "xyz".index(quadrant[1])
        sign = 1.0 if quadrant[0] == "+" else -1.0
        across = [i for i in range(3) if i != axis and not (kind == "cylinder" and i == 2)][0]
        p1 = rng.normal(size=3) * 0.3 * scale
        p2 = rng.normal(size=3) * 0.3 * scale
        p1[across] = -scale * rng.uniform(1.2, 3.0)
        p2[across] = scale * rng.uniform(1.2, 3.0)
        p1[axis] = -sign * scale * rng.uniform(0.0, 0.9)
        p2[axis] = -sign * scale * rng.uniform(0.0, 0.9)
        return p1, p2
    if u < 0.15:
        # anywhere in a box: often misses, sometimes inside
        return rng.uniform(-3 * scale, 3 * scale, 3), rng.uniform(-3 * scale, 3 * scale, 3)
    d1 = unit(rng)
    d2 = -d1 + 0.8 * unit(rng)
    d2 /= np.linalg.norm(d2)
    p1 = d1 * scale * rng.uniform(1.1, 4.0)
    p2 = d2 * scale * rng.uniform(1.1, 4.0)
    if kind == "cylinder":
        # spread along the axis too
        p1[2] += rng.uniform(-2, 2) * scale
        p2[2] += rng.uniform(-2, 2) * scale
    return p1, p2


def make_wrap(kind, rng):
    if kind == "cylinder":
        w = osim.WrapCylinder()
        radius = rng.uniform(0.02, 0.06)
        length = rng.uniform(0.05, 0.4)
        w.set_radius(radius)
        w.set_length(length)
        return w, [radius, length], radius
    if kind == "ellipsoid":
        w = osim.WrapEllipsoid()
        dims = rng.uniform(0.02, 0.07, 3)
        w.set_dimensions(osim.Vec3(*dims))
        return w, list(dims), float(np.mean(dims))
    w = osim.WrapSphere()
    radius = rng.uniform(0.02, 0.06)
    w.set_radius(radius)
    return w, [radius], radius


def run_case(kind, rng, second_wrap=False):
    model = osim.Model()
    ground = model.getGround()
    wrap, dims, scale = make_wrap(kind, rng)
    quadrant = QUADRANTS[rng.integers(len(QUADRANTS))]
    rot = rng.uniform(-math.pi, math.pi, 3)
    trans = rng.uniform(-0.1, 0.1, 3)
    wrap.setName("wrap")
    wrap.set_xyz_body_rotation(osim.Vec3(*rot))
    wrap.set_translation(osim.Vec3(*trans))
    wrap.set_quadrant(quadrant)
    ground.addWrapObject(wrap)

    r = body_fixed_xyz(rot)
    p1l, p2l = sample_points(rng, scale, kind, quadrant, dims)
    p1g = r @ p1l + trans
    p2g = r @ p2l + trans
    # the wrap frame coordinates exactly as the Rust side receives them
    p1l = r.T @ (p1g - trans)
    p2l = r.T @ (p2g - trans)

    spring = osim.PathSpring("spring", 1.0, 1.0, 0.0)
    path = spring.updGeometryPath()
    path.appendNewPathPoint("p1", ground, osim.Vec3(*p1g))
    path.appendNewPathPoint("p2", ground, osim.Vec3(*p2g))
    path.addPathWrap(wrap)
    method = "hybrid"
    if kind == "ellipsoid":
        method = ["hybrid", "hybrid", "midpoint", "axial"][rng.integers(4)]
        path.updWrapSet().get(0).set_method(method)
    if second_wrap:
        # A second PathWrap that never engages (a 1 mm sphere 10 m away): with two wraps OpenSim
        # no longer flags the wrap as single and iterates the cylinder's tangent points.
        far = osim.WrapSphere()
        far.setName("far")
        far.set_radius(0.001)
        far.set_translation(osim.Vec3(10.0, 10.0, 10.0))
        ground.addWrapObject(far)
        path.addPathWrap(far)
    model.addForce(spring)
    state = model.initSystem()
    model.realizePosition(state)

    gp = spring.getGeometryPath()
    length = gp.getLength(state)
    current = gp.getCurrentPath(state)
    row = {
        "kind": kind,
        "dims": dims,
        "quadrant": quadrant,
        "rot": list(rot),
        "trans": list(trans),
        "p1_ground": list(p1g),
        "p2_ground": list(p2g),
        "p1": list(p1l),
        "p2": list(p2l),
        "length": length,
        "method": method,
    }
    if current.getSize() == 4:
        pw = gp.getWrapSet().get(0)
        r1g = np.array([current.get(1).getLocation(state)[i] for i in range(3)])
        r2g = np.array([current.get(2).getLocation(state)[i] for i in range(3)])
        wrap_point2 = osim.PathWrapPoint.safeDownCast(current.get(2))
        surface = wrap_point2.getWrapLength(state)
        npts = wrap_point2.getWrapPath(state).getSize()
        row.update(
            wrapped=1,
            r1=list(r.T @ (r1g - trans)),
            r2=list(r.T @ (r2g - trans)),
            surface_length=surface,
            n_wrap_pts=npts,
        )
        assert pw.getMethodName() == method, (pw.getMethodName(), method)
    else:
        row.update(wrapped=0, r1=[math.nan] * 3, r2=[math.nan] * 3,
                   surface_length=0.0, n_wrap_pts=0)
    return row


def run_moment_arm_case(kind, rng, second_wrap=False):
    """A path from ground over the wrap object (on ground) to a body on a PinJoint: OpenSim's
    length and moment arm about the pin, with the pin axis and a point on it in the wrap frame."""
    model = osim.Model()
    ground = model.getGround()
    wrap, dims, scale = make_wrap(kind, rng)
    quadrant = QUADRANTS[rng.integers(len(QUADRANTS))]
    rot = rng.uniform(-math.pi, math.pi, 3)
    trans = rng.uniform(-0.1, 0.1, 3)
    wrap.setName("wrap")
    wrap.set_xyz_body_rotation(osim.Vec3(*rot))
    wrap.set_translation(osim.Vec3(*trans))
    wrap.set_quadrant(quadrant)
    ground.addWrapObject(wrap)
    r = body_fixed_xyz(rot)

    pin_location = trans + rng.normal(size=3) * 0.1
    pin_orientation = rng.uniform(-math.pi, math.pi, 3)
    arm = osim.Body("arm", 1.0, osim.Vec3(0), osim.Inertia(0.01))
    model.addBody(arm)
    pin = osim.PinJoint("pin", ground, osim.Vec3(*pin_location), osim.Vec3(*pin_orientation),
                        arm, osim.Vec3(0), osim.Vec3(0))
    model.addJoint(pin)
    q = rng.uniform(-1.0, 1.0)

    p1l, p2l = sample_points(rng, scale, kind, quadrant, dims)
    p1g = r @ p1l + trans
    p2g = r @ p2l + trans
    # p2's station on the arm at angle q: ground = R_P Rz(q) x + c
    rp = body_fixed_xyz(pin_orientation)
    rz = body_fixed_xyz([0.0, 0.0, q])
    p2_arm = (rp @ rz).T @ (p2g - pin_location)

    spring = osim.PathSpring("spring", 1.0, 1.0, 0.0)
    path = spring.updGeometryPath()
    path.appendNewPathPoint("p1", ground, osim.Vec3(*p1g))
    path.appendNewPathPoint("p2", arm, osim.Vec3(*p2_arm))
    path.addPathWrap(wrap)
    if second_wrap:
        far = osim.WrapSphere()
        far.setName("far")
        far.set_radius(0.001)
        far.set_translation(osim.Vec3(10.0, 10.0, 10.0))
        ground.addWrapObject(far)
        path.addPathWrap(far)
    model.addForce(spring)
    state = model.initSystem()
    coord = pin.getCoordinate()
    coord.setValue(state, q)
    model.realizePosition(state)
    gp = spring.getGeometryPath()
    p2_now = np.array([gp.getPathPointSet().get(1).getLocationInGround(state)[i] for i in range(3)])
    assert np.linalg.norm(p2_now - p2g) < 1e-12
    return {
        "dims": dims,
        "quadrant": quadrant,
        "p1": list(r.T @ (p1g - trans)),
        "p2": list(r.T @ (p2g - trans)),
        "axis": list(r.T @ (rp @ np.array([0.0, 0.0, 1.0]))),
        "pivot": list(r.T @ (pin_location - trans)),
        "wrapped": int(gp.getCurrentPath(state).getSize() == 4),
        "length": gp.getLength(state),
        "moment_arm": gp.computeMomentArm(state, coord),
    }


def write_moment_arms(name, rows):
    ndims = len(rows[0]["dims"])
    header = ["case"] + [f"dim{i}" for i in range(ndims)] + ["quadrant"]
    for key in ["p1", "p2", "axis", "pivot"]:
        header += [f"{key}_{c}" for c in "xyz"]
    header += ["wrapped", "length", "moment_arm"]
    path = os.path.join(OUT_DIR, f"wrap_{name}_moment_arms.csv")
    with open(path, "w", newline="") as f:
        f.write(f"# OpenSim {osim.__version__} {name} moment arms about a PinJoint; written by "
                f"crates/musculo/scripts/wrap_reference.py (seed {SEED})\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for i, row in enumerate(rows):
            vals = [i] + [repr(float(x)) for x in row["dims"]] + [row["quadrant"]]
            for key in ["p1", "p2", "axis", "pivot"]:
                vals += [repr(float(x)) for x in row[key]]
            vals += [row["wrapped"], repr(float(row["length"])), repr(float(row["moment_arm"]))]
            w.writerow(vals)
    print(f"{path}: {len(rows)} cases, {sum(r['wrapped'] for r in rows)} wrapped")


def write(kind, rows, suffix=""):
    ndims = len(rows[0]["dims"])
    header = ["case"] + [f"dim{i}" for i in range(ndims)] + ["quadrant", "method"]
    for name in ["rot", "trans", "p1_ground", "p2_ground", "p1", "p2"]:
        header += [f"{name}_{c}" for c in "xyz"]
    header += ["wrapped", "length", "surface_length", "n_wrap_pts"]
    header += [f"r1_{c}" for c in "xyz"] + [f"r2_{c}" for c in "xyz"]
    path = os.path.join(OUT_DIR, f"wrap_{kind}{suffix}.csv")
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        f.write(f"# OpenSim {osim.__version__} {kind} wrap reference; written by "
                "crates/musculo/scripts/wrap_reference.py (seed {SEED})\n".replace("{SEED}", str(SEED)))
        w.writerow(header)
        for i, row in enumerate(rows):
            vals = [i] + [repr(float(x)) for x in row["dims"]] + [row["quadrant"], row["method"]]
            for name in ["rot", "trans", "p1_ground", "p2_ground", "p1", "p2"]:
                vals += [repr(float(x)) for x in row[name]]
            vals += [row["wrapped"], repr(float(row["length"])), repr(float(row["surface_length"])),
                     row["n_wrap_pts"]]
            vals += [repr(float(x)) for x in row["r1"]] + [repr(float(x)) for x in row["r2"]]
            w.writerow(vals)
    wrapped = sum(r["wrapped"] for r in rows)
    print(f"{path}: {len(rows)} cases, {wrapped} wrapped")


def main():
    osim.Logger.setLevelString("Error")
    osim.Logger.removeFileSink()  # no opensim.log in the working directory
    os.makedirs(OUT_DIR, exist_ok=True)
    for k, kind in enumerate(["cylinder", "ellipsoid", "sphere"]):
        rng = np.random.default_rng(SEED + k)
        rows = [run_case(kind, rng) for _ in range(N_CASES[kind])]
        write(kind, rows)
    rng = np.random.default_rng(SEED + 10)
    rows = [run_case("cylinder", rng, second_wrap=True) for _ in range(160)]
    write("cylinder", rows, "_two_wraps")
    for k, (name, kind, second) in enumerate([("cylinder", "cylinder", False),
                                              ("cylinder_two_wraps", "cylinder", True),
                                              ("ellipsoid", "ellipsoid", False),
                                              ("sphere", "sphere", False)]):
        rng = np.random.default_rng(SEED + 20 + k)
        rows = [run_moment_arm_case(kind, rng, second) for _ in range(80)]
        write_moment_arms(name, rows)


if __name__ == "__main__":
    main()
