#!/usr/bin/env python3
"""Reference values of the Millard 2012 muscle curves from OpenSim 4.6 (PyPI `opensim==4.6`).

Writes into `crates/musculo/reference/`:

- `millard_curves.csv`: `ActiveForceLengthCurve` and `FiberForceLengthCurve` values
  (`calcValue`) and slopes (`calcDerivative`, order 1) at normalised fibre lengths 0.2-2.2, for
  OpenSim's default curves, lenhart2015's active curve (`minimum_value` 0) and a passive curve
  with every optional property given;
- `lenhart2015_fibers.csv`: for every lenhart2015 muscle at three poses of the walking trial's
  range (the knee at 0, 0.6 and 1.2 rad, the hip at 0.3 rad, the rest at the defaults) with the
  tendon rigid (`ignore_tendon_compliance` true): path length, normalised fibre length, cosine
  of the pennation angle, and the active and passive force multipliers, as OpenSim computes
  them.

The JAM-only components (Smith2018ArticularContactForce, Smith2018ContactMesh) are removed from
a temporary copy of the model before OpenSim loads it, as the model's README says.

Run: python3 crates/musculo/scripts/muscle_curves_reference.py [path/to/lenhart2015]
"""

import csv
import os
import re
import sys
import tempfile

import numpy as np
import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "reference")
DATA = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "data", "lenhart2015")


def fmt(v):
    return repr(float(v))


def curves():
    afl = osim.ActiveForceLengthCurve()
    afl0 = osim.ActiveForceLengthCurve()
    afl0.setMinValue(0.0)
    ffl = osim.FiberForceLengthCurve()
    ffl_given = osim.FiberForceLengthCurve()
    ffl_given.setCurveStrains(0.05, 0.6)
    ffl_given.setOptionalProperties(0.3, 3.5, 0.6)
    rows = []
    for name, c in (("active_default", afl), ("active_min0", afl0), ("passive_default", ffl),
                    ("passive_given", ffl_given)):
        for x in np.linspace(0.2, 2.2, 101):
            rows.append([name, fmt(x), fmt(c.calcValue(float(x))), fmt(c.calcDerivative(float(x), 1))])
    with open(os.path.join(OUT, "millard_curves.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["curve", "norm_fiber_length", "value", "slope"])
        w.writerows(rows)


def fibers():
    text = open(os.path.join(DATA, "lenhart2015.osim")).read()
    text = re.sub(r"<Smith2018ArticularContactForce.*?</Smith2018ArticularContactForce>", "", text, flags=re.S)
    text = re.sub(r"<Smith2018ContactMesh.*?</Smith2018ContactMesh>", "", text, flags=re.S)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "lenhart2015_core.osim")
        open(path, "w").write(text)
        model = osim.Model(path)
        muscles = model.getMuscles()
        for i in range(muscles.getSize()):
            m = osim.Millard2012EquilibriumMuscle.safeDownCast(muscles.get(i))
            m.set_ignore_tendon_compliance(True)
            m.set_ignore_activation_dynamics(True)
        state = model.initSystem()
        cs = model.getCoordinateSet()
        rows = []
        for pose, knee in enumerate((0.0, 0.6, 1.2)):
            for i in range(cs.getSize()):
                c = cs.get(i)
                c.setValue(state, c.getDefaultValue(), False)
                c.setSpeedValue(state, 0.0)
            cs.get("knee_flex_r").setValue(state, knee, False)
            cs.get("hip_flex_r").setValue(state, 0.3, False)
            model.realizeDynamics(state)
            for i in range(muscles.getSize()):
                m = muscles.get(i)
                rows.append([pose, fmt(knee), m.getName(), fmt(m.getLength(state)),
                             fmt(m.getNormalizedFiberLength(state)), fmt(m.getCosPennationAngle(state)),
                             fmt(m.getActiveForceLengthMultiplier(state)),
                             fmt(m.getPassiveForceMultiplier(state))])
    with open(os.path.join(OUT, "lenhart2015_fibers.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["pose", "knee_flex_r", "muscle", "length", "norm_fiber_length", "cos_pennation",
                    "active_multiplier", "passive_multiplier"])
        w.writerows(rows)


def main():
    print("OpenSim", osim.GetVersionAndDate())
    curves()
    fibers()


if __name__ == "__main__":
    main()
