"""The OpenSim 4.6 peer of arthro's slab-and-cap benchmark (issue 16).

The same problem for both tools: a 20 x 20 mm flat layer 8 mm thick (linear foundation,
E = 463 MPa, nu = 0.46) under an R = 30 mm spherical cap pressed 0.1 mm deep, at layer element
sizes 0.5, 0.25 and 0.1 mm (3 200, 12 800, 80 000 top-surface triangles). OpenSim's
ElasticFoundationForce puts one spring on each triangle of the layer's ContactMesh; the cap is
either an analytic ContactSphere or a closed ContactMesh (arthro's 6 714-triangle cap closed by a
fan over its rim). The layer is closed into a box (sides and a bottom fan) because Simbody's
contact meshes must be closed; those triangles never touch the cap.

One evaluation = move the cap 1 nm (a Position-stage change) and realizeDynamics; timed over many
repetitions. arthro's side runs in the same process via
`cargo run --release -p arthro-contact --example slab_cap -- --write-meshes DIR`, which also
writes the meshes this script reads, so both tools see the same triangles.

Checks: each tool's total force against the closed form
F = k * integral of depth over the footprint, k = E (1 - nu) / ((1 + nu)(1 - 2 nu) h).

Run from the workspace root: `python3 crates/contact/scripts/opensim_peer.py [--quick]`
(requires `pip install opensim`, 4.6).
"""

import math
import os
import subprocess
import sys
import tempfile
import time

import opensim as osim

E, NU, H = 463.0, 0.46, 8.0  # MPa, -, mm
R, DEPTH = 30.0, 0.1  # mm
K_MM = E * (1 - NU) / ((1 + NU) * (1 - 2 * NU) * H)  # N/mm^3
K_SI = K_MM * 1e9  # N/m^3 (Simbody: pressure per unit depth)


def closed_form_force():
    a2 = 2 * R * DEPTH - DEPTH**2
    volume = math.pi * a2 * (DEPTH - R) + 2 * math.pi / 3 * (R**3 - (R - DEPTH) ** 3)
    return K_MM * volume


def read_obj(path):
    vs, fs = [], []
    with open(path) as f:
        for line in f:
            p = line.split()
            if p and p[0] == "v":
                vs.append([float(x) for x in p[1:4]])
            elif p and p[0] == "f":
                fs.append([int(x) - 1 for x in p[1:4]])
    return vs, fs


def boundary_loop(faces):
    """Directed boundary edges (a -> b as they appear in the faces), chained into one loop."""
    count = {}
    for f in faces:
        for i in range(3):
            a, b = f[i], f[(i + 1) % 3]
            count[(a, b)] = count.get((a, b), 0) + 1
    nxt = {a: b for (a, b) in count if (b, a) not in count}
    start = next(iter(nxt))
    loop, v = [start], nxt[start]
    while v != start:
        loop.append(v)
        v = nxt[v]
    assert len(loop) == len(nxt), "boundary is not a single loop"
    return loop


def signed_volume(vs, fs):
    s = 0.0
    for a, b, c in fs:
        (x1, y1, z1), (x2, y2, z2), (x3, y3, z3) = vs[a], vs[b], vs[c]
        s += x1 * (y2 * z3 - z2 * y3) - y1 * (x2 * z3 - z2 * x3) + z1 * (x2 * y3 - y2 * x3)
    return s / 6


def close_with_fan(vs, fs, loop, centre):
    """Closes an open surface: a fan from `centre` over its boundary loop, wound to match."""
    vs, fs = list(vs), list(fs)
    c = len(vs)
    vs.append(centre)
    n = len(loop)
    for i in range(n):
        a, b = loop[i], loop[(i + 1) % n]
        fs.append([b, a, c])
    return vs, fs


def closed_layer(top_vs, top_fs):
    """The layer's top surface (z = 0) closed into an 8 mm box: side strips and a bottom fan."""
    loop = boundary_loop(top_fs)
    vs, fs = list(top_vs), list(top_fs)
    bottom = {}
    for v in loop:
        bottom[v] = len(vs)
        x, y, _ = top_vs[v]
        vs.append([x, y, -H])
    n = len(loop)
    for i in range(n):
        a, b = loop[i], loop[(i + 1) % n]
        fs.append([b, a, bottom[a]])
        fs.append([b, bottom[a], bottom[b]])
    bottom_loop = [bottom[v] for v in loop]  # its edges run against the side strips'
    c = len(vs)
    vs.append([0.0, 0.0, -H])
    for i in range(n):
        a, b = bottom_loop[i], bottom_loop[(i + 1) % n]
        fs.append([b, a, c])
    return vs, fs


def write_obj_m(path, vs, fs, shift_z_mm=0.0):
    with open(path, "w") as f:
        for x, y, z in vs:
            f.write(f"v {x * 1e-3:.17g} {y * 1e-3:.17g} {(z + shift_z_mm) * 1e-3:.17g}\n")
        for a, b, c in fs:
            f.write(f"f {a + 1} {b + 1} {c + 1}\n")


def build_model(layer_file, cap):
    """A free cap body over a ground-fixed layer; `cap` is ("sphere", None) or ("mesh", file)."""
    model = osim.Model()
    model.setGravity(osim.Vec3(0, 0, 0))
    body = osim.Body("cap", 1.0, osim.Vec3(0), osim.Inertia(1, 1, 1))
    model.addBody(body)
    joint = osim.FreeJoint("free", model.getGround(), body)
    model.addJoint(joint)
    layer = osim.ContactMesh(layer_file, osim.Vec3(0), osim.Vec3(0), model.getGround(), "layer")
    model.addContactGeometry(layer)
    if cap[0] == "sphere":
        indenter = osim.ContactSphere(R * 1e-3, osim.Vec3(0), body, "indenter")
    else:
        indenter = osim.ContactMesh(cap[1], osim.Vec3(0), osim.Vec3(0), body, "indenter")
    model.addContactGeometry(indenter)
    force = osim.ElasticFoundationForce()
    force.setName("foundation")
    force.addGeometry("layer")
    force.addGeometry("indenter")
    force.setStiffness(K_SI)
    force.setDissipation(0.0)
    force.setStaticFriction(0.0)
    force.setDynamicFriction(0.0)
    force.setViscousFriction(0.0)
    model.addForce(force)
    state = model.initSystem()
    tz = model.getCoordinateSet().get(5)  # free_tz
    tz.setValue(state, (R - DEPTH) * 1e-3, False)
    return model, state, force, tz


def normal_force(model, state, force):
    """The compressive force (N) of the foundation on the layer: minus its z force on ground."""
    model.realizeDynamics(state)
    labels = force.getRecordLabels()
    values = force.getRecordValues(state)
    for i in range(labels.getSize()):
        if labels.get(i) == "foundation.ground.force.Z":
            return -values.get(i)
    raise RuntimeError("no layer force in " + ", ".join(labels.get(i) for i in range(labels.getSize())))


def time_evaluation(model, state, tz, budget_s):
    """Median ms per (1 nm cap move + realizeDynamics) over 5 batches of about budget_s / 5."""
    z0 = (R - DEPTH) * 1e-3
    n = 1
    while True:
        t = time.perf_counter()
        for i in range(n):
            tz.setValue(state, z0 + (i % 2) * 1e-9, False)
            model.realizeDynamics(state)
        if time.perf_counter() - t > budget_s / 5 or n > 1 << 20:
            break
        n *= 2
    batches = []
    for _ in range(5):
        t = time.perf_counter()
        for i in range(n):
            tz.setValue(state, z0 + (i % 2) * 1e-9, False)
            model.realizeDynamics(state)
        batches.append((time.perf_counter() - t) * 1e3 / n)
    batches.sort()
    return batches[2]


def main():
    quick = "--quick" in sys.argv[1:]
    budget = 0.5 if quick else 2.0
    work = tempfile.mkdtemp(prefix="slab_cap_")
    out = subprocess.run(
        ["cargo", "run", "--release", "-q", "-p", "arthro-contact", "--example", "slab_cap",
         "--", "--write-meshes", work],
        check=True, capture_output=True, text=True,
    ).stdout.strip().splitlines()
    header = out[0].split("\t")
    arthro = [dict(zip(header, row.split("\t"))) for row in out[1:]]

    cap_vs, cap_fs = read_obj(os.path.join(work, "cap.obj"))
    rim = boundary_loop(cap_fs)
    rim_z = sum(cap_vs[v][2] for v in rim) / len(rim)
    cap_vs, cap_fs = close_with_fan(cap_vs, cap_fs, rim, [0.0, 0.0, rim_z])
    assert signed_volume(cap_vs, cap_fs) > 0, "closed cap is inside out"
    cap_file = os.path.join(work, "cap_closed_m.obj")
    write_obj_m(cap_file, cap_vs, cap_fs, shift_z_mm=-R)  # body origin at the sphere centre

    closed = closed_form_force()
    rows = []
    for a in arthro:
        h = float(a["element_size_mm"])
        top_vs, top_fs = read_obj(os.path.join(work, f"layer_{a['element_size_mm']}.obj"))
        vs, fs = closed_layer(top_vs, top_fs)
        assert signed_volume(vs, fs) > 0, "closed layer is inside out"
        layer_file = os.path.join(work, f"layer_{a['element_size_mm']}_closed_m.obj")
        write_obj_m(layer_file, vs, fs)
        res = {}
        for kind in ("sphere", "mesh"):
            model, state, force, tz = build_model(layer_file, (kind, cap_file))
            f = normal_force(model, state, force)
            ms = time_evaluation(model, state, tz, budget)
            res[kind] = (f, ms)
        rows.append((h, int(a["elements"]), float(a["force_n"]), float(a["ms_per_evaluation"]), res))

    print(f"closed form: F = {closed:.2f} N (k = {K_MM:.3f} N/mm^3, footprint radius "
          f"{math.sqrt(2 * R * DEPTH - DEPTH**2):.3f} mm)")
    print()
    print("| layer elements | force N: arthro / OpenSim sphere / OpenSim mesh | "
          "ms: arthro, one thread | ms: OpenSim, analytic sphere | ms: OpenSim, mesh against mesh | "
          "arthro / OpenSim sphere (goal <= 1) | OpenSim mesh / arthro (goal >= 20) |")
    print("|---|---|---|---|---|---|---|")
    for h, n, fa, ta, res in rows:
        (fs_, ts), (fm, tm) = res["sphere"], res["mesh"]
        print(f"| {n} ({h} mm) | {fa:.1f} / {fs_:.1f} / {fm:.1f} | {ta:.3f} | {ts:.3f} | {tm:.3f} | "
              f"{ta / ts:.2f} | {tm / ta:.1f} |")
    bad = [(n, f) for h, n, fa, ta, res in rows for f in (fa, res["sphere"][0], res["mesh"][0])
           if abs(f - closed) > 0.05 * closed]
    if bad:
        print(f"WARNING: forces more than 5 % from the closed form: {bad}")
        sys.exit(1)


if __name__ == "__main__":
    main()
