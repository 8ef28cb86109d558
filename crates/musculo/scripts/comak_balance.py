#!/usr/bin/env python3
"""OpenSim 4.6 (PyPI `opensim==4.6`) re-checks the equations of motion at arthro's COMAK
solution of the lenhart2015 walking example.

Input: the results directory of

    arthro comak --settings crates/musculo/data/lenhart2015/walking_comak_settings.xml \
        --results-dir DIR

(`walking_kinematics.sto`, `walking_force.sto`, `walking_activation.sto`,
`walking_generalized_forces.sto`).

For each frame of FRAMES, OpenSim's model is put in arthro's full state (every coordinate's
value, speed and acceleration from `walking_kinematics.sto`: the primary and prescribed ones as
arthro processed them, the secondary ones arthro's solution, their speeds `(q - q_prev) / dt`,
their accelerations zero). Then, all by OpenSim:

- `tau`: OpenSim's `InverseDynamicsSolver` with the external loads of
  `overground_17_ext_loads.xml` added to the model as OpenSim's own `ExternalLoads`, the muscles
  excluded (`appliesForce` false): inertia, gravity, ground reactions, and the model's
  `Blankevoort1991Ligament`s (OpenSim core, with their damping) and `SpringGeneralizedForce`s
  applied by OpenSim;
- `ligaments_osim`, `springs_osim`: the generalized forces of those two groups alone (the
  difference of the inverse dynamics with and without them);
- `muscles_osim`: each muscle's moment arm from OpenSim's `GeometryPath.computeMomentArm`
  times arthro's muscle force (`walking_force.sto`).

From arthro's `walking_generalized_forces.sto` come only the groups OpenSim cannot compute:
`contact` (the `Smith2018ArticularContactForce`s are OpenSim-JAM components, not in OpenSim
4.6, and are removed so that OpenSim loads the model), `reserves` (the reserve actuators of
`lenhart2015_reserve_actuators.xml` at arthro's controls) and `damping` (COMAK's damping on the
secondary coordinates, a term of COMAK's problem, not a model force).

The imbalance per coordinate, N m or N, is

    muscles_osim + contact + reserves + damping - tau

(zero when the equations of motion hold). Written to `crates/musculo/reference/`:

- `comak_balance.csv`: per frame and per primary and secondary coordinate, the terms above,
  the imbalance, and arthro's own values of the same groups (`*_arthro`) beside OpenSim's;
- `comak_balance_state.csv`: the state the check was made at (per frame: every coordinate's
  value, speed and acceleration, the muscle activations and the reserve controls), so that the
  Rust test `tests/comak_balance.rs` re-evaluates arthro's generalized forces there with the
  current code.

Run: python3 crates/musculo/scripts/comak_balance.py DIR [path/to/lenhart2015]
"""

import csv
import os
import re
import sys
import tempfile

import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "reference")
RESULTS = sys.argv[1]
DATA = sys.argv[2] if len(sys.argv) > 2 else os.path.join(HERE, "..", "data", "lenhart2015")
PREFIX = "walking"
# Stance (heel strike, loading, the tibiofemoral peak near 1.79 s, push-off) and swing.
FRAMES = [1.21, 1.30, 1.45, 1.60, 1.79, 1.95, 2.10, 2.25]
PRIMARY = ["hip_flex_r", "hip_add_r", "hip_rot_r", "knee_flex_r", "ankle_flex_r"]
SECONDARY = ["knee_add_r", "knee_rot_r", "knee_tx_r", "knee_ty_r", "knee_tz_r",
             "pf_flex_r", "pf_rot_r", "pf_tilt_r", "pf_tx_r", "pf_ty_r", "pf_tz_r"]


def read_sto(path):
    """An OpenSim storage file as (column names, rows of floats)."""
    lines = open(path).read().splitlines()
    i = lines.index("endheader")
    names = lines[i + 1].split("\t")
    rows = [[float(v) for v in line.split("\t")] for line in lines[i + 2:] if line.strip()]
    return names, rows


def row_at(rows, t):
    return min(rows, key=lambda r: abs(r[0] - t))


def core_model(tmp):
    text = open(os.path.join(DATA, "lenhart2015.osim")).read()
    text = re.sub(r"<Smith2018ArticularContactForce.*?</Smith2018ArticularContactForce>", "", text, flags=re.S)
    text = re.sub(r"<Smith2018ContactMesh.*?</Smith2018ContactMesh>", "", text, flags=re.S)
    path = os.path.join(tmp, "lenhart2015_core.osim")
    open(path, "w").write(text)
    return path


def external_loads(tmp):
    ext = open(os.path.join(DATA, "motion_data", "overground_17_ext_loads.xml")).read()
    grf = os.path.join(os.path.abspath(DATA), "motion_data", "overground_17_grf.mot")
    ext = ext.replace("<datafile>overground_17_grf.mot</datafile>", "<datafile>%s</datafile>" % grf)
    path = os.path.join(tmp, "ext_loads.xml")
    open(path, "w").write(ext)
    return path


def fmt(v):
    """12 significant digits: the terms are below 2e3 N, so 2e-9 N, far below what is compared."""
    return "%.12g" % float(v)


def main():
    print("OpenSim", osim.GetVersionAndDate())
    kin_names, kin_rows = read_sto(os.path.join(RESULTS, PREFIX + "_kinematics.sto"))
    force_names, force_rows = read_sto(os.path.join(RESULTS, PREFIX + "_force.sto"))
    act_names, act_rows = read_sto(os.path.join(RESULTS, PREFIX + "_activation.sto"))
    gf_names, gf_rows = read_sto(os.path.join(RESULTS, PREFIX + "_generalized_forces.sto"))
    with tempfile.TemporaryDirectory() as tmp:
        model = osim.Model(core_model(tmp))
        loads = osim.ExternalLoads(external_loads(tmp), True)
        model.addModelComponent(loads)
        muscles = model.getMuscles()
        for i in range(muscles.getSize()):
            muscles.get(i).set_appliesForce(False)
        state = model.initSystem()
        cs = model.getCoordinateSet()
        coords = [cs.get(i) for i in range(cs.getSize())]
        # Each coordinate's mobility index (the order of OpenSim's generalized speeds).
        uindex = {}
        for c in coords:
            for d in coords:
                d.setSpeedValue(state, 0.0)
            c.setSpeedValue(state, 1.0)
            u = state.getU()
            uindex[c.getName()] = [k for k in range(u.size()) if u.get(k) == 1.0][0]
        fs = model.getForceSet()
        ligaments = [fs.get(i) for i in range(fs.getSize())
                     if fs.get(i).getConcreteClassName() == "Blankevoort1991Ligament"]
        springs = [fs.get(i) for i in range(fs.getSize())
                   if fs.get(i).getConcreteClassName() == "SpringGeneralizedForce"]
        solver = osim.InverseDynamicsSolver(model)
        balance = []
        state_rows = []
        for t in FRAMES:
            kr = row_at(kin_rows, t)
            time = kr[0]
            kv = dict(zip(kin_names, kr))
            udot = osim.Vector(state.getNU(), 0.0)
            for c in coords:
                p = c.getAbsolutePathString()
                c.setValue(state, kv[p + "/value"], False)
                c.setSpeedValue(state, kv[p + "/speed"])
                udot.set(uindex[c.getName()], kv[p + "/acc"])
                for what in ("value", "speed", "acc"):
                    state_rows.append([repr(time), what, c.getName(), repr(kv[p + "/" + what])])
            state.setTime(time)

            def inverse_dynamics(on_ligaments, on_springs):
                for f in ligaments:
                    f.setAppliesForce(state, on_ligaments)
                for f in springs:
                    f.setAppliesForce(state, on_springs)
                model.realizeVelocity(state)
                tau = solver.solve(state, udot)
                return {c.getName(): tau.get(uindex[c.getName()]) for c in coords}

            bare = inverse_dynamics(False, False)
            no_springs = inverse_dynamics(True, False)
            tau = inverse_dynamics(True, True)
            model.realizePosition(state)
            fr = dict(zip(force_names, row_at(force_rows, t)))
            ar = dict(zip(act_names, row_at(act_rows, t)))
            gr = dict(zip(gf_names, row_at(gf_rows, t)))
            muscle_gf = {n: 0.0 for n in PRIMARY + SECONDARY}
            for i in range(muscles.getSize()):
                m = muscles.get(i)
                force = fr["/forceset/" + m.getName()]
                state_rows.append([repr(time), "activation", m.getName(), repr(ar["/forceset/" + m.getName()])])
                if force == 0.0:
                    continue
                gp = m.getGeometryPath()
                for n in muscle_gf:
                    muscle_gf[n] += force * gp.computeMomentArm(state, cs.get(n))
            muscle_names = {"/forceset/" + muscles.get(i).getName() for i in range(muscles.getSize())}
            for name in act_names[1:]:
                if name not in muscle_names:
                    state_rows.append([repr(time), "reserve", name.split("/")[-1], repr(ar[name])])
            for n in PRIMARY + SECONDARY:
                p = cs.get(n).getAbsolutePathString()
                g = {k: gr[p + "/" + k] for k in ("muscles", "ligaments", "contact", "springs", "reserves",
                                                   "damping", "inverse_dynamics")}
                lig = bare[n] - no_springs[n]
                spr = no_springs[n] - tau[n]
                imbalance = muscle_gf[n] + g["contact"] + g["reserves"] + g["damping"] - tau[n]
                balance.append([repr(time), n, "primary" if n in PRIMARY else "secondary",
                                fmt(tau[n]), fmt(muscle_gf[n]), fmt(lig), fmt(spr),
                                fmt(g["contact"]), fmt(g["reserves"]), fmt(g["damping"]), fmt(imbalance),
                                fmt(g["inverse_dynamics"] - g["ligaments"] - g["springs"]),
                                fmt(g["muscles"]), fmt(g["ligaments"]), fmt(g["springs"])])
            worst = max(abs(float(r[10])) for r in balance if r[0] == repr(time) and r[2] == "primary")
            print("t %.2f s: largest primary imbalance %.3e" % (time, worst))
    with open(os.path.join(OUT, "comak_balance.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", "coordinate", "role", "tau_osim", "muscles_osim", "ligaments_osim", "springs_osim",
                    "contact_arthro", "reserves_arthro", "damping_arthro", "imbalance",
                    "tau_arthro", "muscles_arthro", "ligaments_arthro", "springs_arthro"])
        w.writerows(balance)
    with open(os.path.join(OUT, "comak_balance_state.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", "kind", "name", "value"])
        w.writerows(state_rows)


if __name__ == "__main__":
    main()
