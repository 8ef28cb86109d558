#!/usr/bin/env python3
"""A reduced COMAK problem solved by scipy's SLSQP: a planar knee, as the reference of
`tests/comak_planar_slsqp.rs`.

The model (`reference/comak_planar_knee.osim`, built here with the OpenSim 4.6 API from plain
OpenSim elements):

- the femur is the ground; the tibia (mass M at COM in its frame) hangs on a `CustomJoint`
  `knee` with three coordinates: `knee_flex` (rotation about z; primary, prescribed by the
  coordinates file) and the secondary `knee_tx` (anterior translation) and `knee_ty`
  (superior translation), each held by a `SpringGeneralizedForce` (the ligament spring);
- three `Millard2012EquilibriumMuscle`s with straight two-point paths from the femur (ground)
  to the tibia: two anterior (`vasti`, `rectus`), one posterior (`hamstring`);
- one `CoordinateActuator` reserve on each coordinate (COMAK needs one on every primary and
  secondary coordinate), optimal force 1, unbounded control.

The same problem written out here in closed form (not read from OpenSim): with R(q) the
rotation about z, the insertion P_m = R(flex) p_m + (tx, ty), d_m = O_m - P_m, L_m = |d_m|,
the moment arms r_mc = -dL_m/dq_c = d_m . dP_m/dq_c / L_m; gravity's requirement at rest
tau = dV/dq with V = M g y_com (static: the coordinates file holds each angle constant, so
speeds and accelerations vanish). The closed form's moment arms and inverse dynamics are
checked here against OpenSim 4.6 (`computeMomentArm`, `InverseDynamicsSolver`) at every case.

COMAK's problem (arthro's `src/comak/mod.rs`, from OpenSim-JAM's COMAKTool / COMAKTarget):
minimise sum_m 1e6 V_m a_m^2 (V_m = l_opt F_max normalised by the largest; weights 1, desired
activations 0) + sum_r 1000 (u_r F_r)^2 subject to, on each coordinate c,
sum_m a_m F_m r_mc + u_c F_c + Q_spring,c - tau_c = 0, 0 <= a_m <= 1 (comak_damping 0, so that
each frame is the static optimum; max_change 0.05 m, not reached).

Solved by `scipy.optimize.minimize(method="SLSQP")` with ftol FTOL, the unknowns scaled as
arthro's (activations, reserve controls, translations in millimetres), at FLEXION_DEG; the
result, with the first-order optimality residual of SLSQP's solution computed here
(least-squares multipliers, relative to the cost gradient's largest entry, as arthro's
`kkt_residual`), its largest constraint residual and the solution's sensitivity to an error in
the Lagrangian's gradient (`sensitivity`: the 2-norm of Z (Z^T W Z)^-1 Z^T, W the Lagrangian's
Hessian, Z the null space of the constraints and active bounds), written to
`reference/comak_planar_slsqp.csv`.

The same with arthro's physiological-muscle option (`ComakOptions::physiological_muscles`):
the muscle force `F_max (a f_L + f_PE)` at the rigid-tendon fibre length (no pennation here),
f_L and f_PE OpenSim 4.6's own default `ActiveForceLengthCurve` and `FiberForceLengthCurve`
(`calcValue`), at PHYSIOLOGICAL_DEG, to `reference/comak_planar_slsqp_physiological.csv`
(its last column 0: the closed form's curves are OpenSim's own).

Run: python3 crates/musculo/scripts/comak_planar_slsqp.py
"""

import csv
import math
import os

import numpy as np
import opensim as osim
from scipy.optimize import minimize

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "reference")
G = 9.80665
MASS = 8.0
COM = (0.0, -0.22)
# (name, origin in the femur = ground (m), insertion in the tibia (m), F_max (N), l_opt (m))
MUSCLES = [
    ("vasti", (0.05, 0.30), (0.06, -0.08), 3000.0, 0.09),
    ("rectus", (0.03, 0.20), (0.05, -0.05), 1200.0, 0.11),
    ("hamstring", (-0.04, 0.25), (-0.03, -0.06), 2000.0, 0.10),
]
# Tendon slack lengths (m): unused by COMAK's own muscle (a F_max); with the physiological muscle
# they put every fibre near its optimal length at 55 deg.
TENDON_SLACK = [0.211, 0.082, 0.217]
# The physiological variant's angles (the fibres between 0.6 and 1.35 optimal lengths).
PHYSIOLOGICAL_DEG = [35.0, 55.0, 75.0]
# (coordinate, stiffness (N/m), rest value (m))
SPRINGS = [("knee_tx", 2.0e4, 0.0), ("knee_ty", 1.0e5, 0.0)]
RESERVE_FORCE = 1.0
FLEXION_DEG = [15.0, 35.0, 55.0, 75.0, 95.0]
FTOL = 1e-12
SPECIFIC_TENSION = 350e3


def build_model(path):
    m = osim.Model()
    m.setName("planar_knee")
    m.setGravity(osim.Vec3(0, -G, 0))
    tibia = osim.Body("tibia", MASS, osim.Vec3(COM[0], COM[1], 0), osim.Inertia(0.1, 0.01, 0.1))
    m.addBody(tibia)
    st = osim.SpatialTransform()
    # rotation1 about z (flexion), rotation2 and 3 constant; translation1 (x) and 2 (y) the
    # secondary coordinates, translation3 constant. A function given to a TransformAxis is
    # adopted by it (`thisown = False`: Python must not free it too).
    for i, (axis, coord) in enumerate([((0, 0, 1), "knee_flex"), ((1, 0, 0), None), ((0, 1, 0), None),
                                       ((1, 0, 0), "knee_tx"), ((0, 1, 0), "knee_ty"), ((0, 0, 1), None)]):
        ta = st.updTransformAxis(i)
        ta.setAxis(osim.Vec3(*axis))
        if coord is not None:
            ta.setCoordinateNames(osim.ArrayStr(coord, 1))
            f = osim.LinearFunction(1.0, 0.0)
        else:
            f = osim.Constant(0.0)
        f.thisown = False
        ta.setFunction(f)
    knee = osim.CustomJoint("knee", m.getGround(), tibia, st)
    m.addJoint(knee)
    for i in range(knee.numCoordinates()):
        c = knee.upd_coordinates(i)
        if c.getName() == "knee_flex":
            c.setRangeMin(-0.5)
            c.setRangeMax(2.5)
        else:
            c.setRangeMin(-0.1)
            c.setRangeMax(0.1)
    for (name, origin, insertion, fmax, lopt), slack in zip(MUSCLES, TENDON_SLACK):
        mus = osim.Millard2012EquilibriumMuscle(name, fmax, lopt, slack, 0.0)
        mus.addNewPathPoint(name + "_origin", m.getGround(), osim.Vec3(origin[0], origin[1], 0))
        mus.addNewPathPoint(name + "_insertion", tibia, osim.Vec3(insertion[0], insertion[1], 0))
        m.addForce(mus)
    for coord, k, rest in SPRINGS:
        sp = osim.SpringGeneralizedForce(coord)
        sp.setName(coord + "_spring")
        sp.setStiffness(k)
        sp.setRestLength(rest)
        sp.setViscosity(0.0)
        m.addForce(sp)
    for coord in ("knee_flex", "knee_tx", "knee_ty"):
        r = osim.CoordinateActuator(coord)
        r.setName(coord + "_reserve")
        r.setOptimalForce(RESERVE_FORCE)
        r.setMinControl(-math.inf)
        r.setMaxControl(math.inf)
        m.addForce(r)
    m.finalizeConnections()
    m.printToXML(path)


def rot(q):
    c, s = math.cos(q), math.sin(q)
    return np.array([[c, -s], [s, c]]), np.array([[-s, -c], [c, -s]])


def mechanics(flex, tx, ty):
    """Closed form: per muscle the moment arms about (flex, tx, ty); gravity's requirement."""
    r, dr = rot(flex)
    arms = []
    for _, o, p, _, _ in MUSCLES:
        p = np.array(p)
        ins = r @ p + np.array([tx, ty])
        d = np.array(o) - ins
        length = np.linalg.norm(d)
        arms.append([d @ (dr @ p) / length, d[0] / length, d[1] / length])
    com = np.array(COM)
    tau = np.array([MASS * G * (dr @ com)[1], 0.0, MASS * G])
    return np.array(arms), tau


def check_against_opensim(path, flex, tx, ty):
    """The closed form's moment arms and inverse dynamics against OpenSim 4.6 at one pose."""
    m = osim.Model(path)
    fs = m.getForceSet()
    for i in range(fs.getSize()):
        fs.get(i).set_appliesForce(False)
    state = m.initSystem()
    cs = m.getCoordinateSet()
    for name, v in (("knee_flex", flex), ("knee_tx", tx), ("knee_ty", ty)):
        cs.get(name).setValue(state, v, False)
    m.realizeVelocity(state)
    arms, tau = mechanics(flex, tx, ty)
    worst = 0.0
    for k, (name, *_rest) in enumerate(MUSCLES):
        gp = osim.Muscle.safeDownCast(m.getMuscles().get(name)).getGeometryPath()
        for j, c in enumerate(("knee_flex", "knee_tx", "knee_ty")):
            worst = max(worst, abs(gp.computeMomentArm(state, cs.get(c)) - arms[k][j]))
    ids = osim.InverseDynamicsSolver(m)
    t = ids.solve(state, osim.Vector(state.getNU(), 0.0))
    # Mobility order: each coordinate's index in the speeds.
    for j, c in enumerate(("knee_flex", "knee_tx", "knee_ty")):
        for d in ("knee_flex", "knee_tx", "knee_ty"):
            cs.get(d).setSpeedValue(state, 0.0)
        cs.get(c).setSpeedValue(state, 1.0)
        u = state.getU()
        iu = [i for i in range(u.size()) if u.get(i) == 1.0][0]
        worst = max(worst, abs(t.get(iu) - tau[j]))
    return worst


def fibers(flex, tx, ty):
    """The physiological muscle (rigid tendon, no pennation, static fibre), with OpenSim 4.6's
    own default curves: per muscle the tendon force per unit activation, F_max f_L(l), and the
    passive force F_max f_PE(l), l = max(L - l_ts, l_min) / l_opt, l_min = 0.4441 l_opt."""
    r, _ = rot(flex)
    afl, ffl = osim.ActiveForceLengthCurve(), osim.FiberForceLengthCurve()
    active, passive = [], []
    for (_, o, p, fmax, lopt), slack in zip(MUSCLES, TENDON_SLACK):
        length = np.linalg.norm(np.array(o) - (r @ np.array(p) + np.array([tx, ty])))
        x = max(length - slack, afl.getMinActiveFiberLength() * lopt) / lopt
        active.append(fmax * afl.calcValue(x))
        passive.append(fmax * ffl.calcValue(x))
    return np.array(active), np.array(passive)


def solve(flex, physiological=False):
    fmax = np.array([mu[3] for mu in MUSCLES])
    vol = np.array([mu[3] * mu[4] / SPECIFIC_TENSION for mu in MUSCLES])
    w = 1e6 * vol / vol.max()
    k = np.array([s[1] for s in SPRINGS])
    rest = np.array([s[2] for s in SPRINGS])
    nm = len(MUSCLES)
    # x = a (3), u (3), tx, ty in mm.

    def cost(x):
        a, u = x[:nm], x[nm:nm + 3]
        return float(w @ a ** 2 + 1000.0 * np.sum((u * RESERVE_FORCE) ** 2))

    def grad(x):
        g = np.zeros_like(x)
        g[:nm] = 2 * w * x[:nm]
        g[nm:nm + 3] = 2000.0 * RESERVE_FORCE ** 2 * x[nm:nm + 3]
        return g

    def residual(x):
        a, u, s = x[:nm], x[nm:nm + 3], x[nm + 3:] * 1e-3
        arms, tau = mechanics(flex, s[0], s[1])
        if physiological:
            act, pas = fibers(flex, s[0], s[1])
            r = (a * act + pas) @ arms + u * RESERVE_FORCE - tau
        else:
            r = (a * fmax) @ arms + u * RESERVE_FORCE - tau
        r[1:] += -k * (s - rest)
        return r

    def jac(x):
        j = np.zeros((3, len(x)))
        arms, _ = mechanics(flex, x[nm + 3] * 1e-3, x[nm + 4] * 1e-3)
        force = fibers(flex, x[nm + 3] * 1e-3, x[nm + 4] * 1e-3)[0] if physiological else fmax
        j[:, :nm] = (arms * force[:, None]).T
        j[:, nm:nm + 3] = np.eye(3) * RESERVE_FORCE
        for i in (nm + 3, nm + 4):
            h = 1e-5  # mm
            xp, xm = x.copy(), x.copy()
            xp[i] += h
            xm[i] -= h
            j[:, i] = (residual(xp) - residual(xm)) / (2 * h)
        return j

    # The objective is scaled by its gradient's size for SLSQP's line search; the reported one is not.
    scale = 1e-4
    x0 = np.zeros(nm + 5)
    bounds = [(0.0, 1.0)] * nm + [(None, None)] * 3 + [(-50.0, 50.0)] * 2
    res = minimize(lambda x: scale * cost(x), x0, jac=lambda x: scale * grad(x), method="SLSQP",
                   bounds=bounds, constraints=[{"type": "eq", "fun": residual, "jac": jac}],
                   options={"ftol": FTOL, "maxiter": 1000})
    assert res.success, res.message
    x = res.x
    # First-order optimality of SLSQP's point, as arthro's kkt_residual measures it.
    g, jm = grad(x), jac(x)
    lo = np.array([b[0] if b[0] is not None else -np.inf for b in bounds])
    hi = np.array([b[1] if b[1] is not None else np.inf for b in bounds])
    at_lo = np.isfinite(lo) & (x - lo <= 1e-10 * (1 + np.abs(lo)))
    at_hi = np.isfinite(hi) & (hi - x <= 1e-10 * (1 + np.abs(hi)))
    free = ~(at_lo | at_hi)
    lam = np.linalg.lstsq(jm[:, free].T, -g[free], rcond=None)[0]
    z = g + jm.T @ lam
    proj = np.where(free, np.abs(z), np.where(at_lo, np.maximum(-z, 0), np.maximum(z, 0)))
    kkt = proj.max() / max(1.0, np.abs(g).max())
    # Sensitivity of the solution to an error in the Lagrangian's gradient: with W the
    # Lagrangian's Hessian (central differences of its gradient at the multipliers above) and Z
    # a basis of the null space of the constraint Jacobian and the active bounds, a gradient
    # error e moves the point by Z (Z^T W Z)^-1 Z^T e to first order; its 2-norm, in the
    # scaled unknowns (activations, reserve controls, translations in mm).
    def lagrangian_gradient(y):
        return grad(y) + jac(y).T @ lam
    n = len(x)
    wh = np.zeros((n, n))
    for i in range(n):
        h = 1e-4
        yp, ym = x.copy(), x.copy()
        yp[i] += h
        ym[i] -= h
        wh[:, i] = (lagrangian_gradient(yp) - lagrangian_gradient(ym)) / (2 * h)
    wh = (wh + wh.T) / 2
    a_mat = np.vstack([jm] + [np.eye(n)[i] for i in range(n) if not free[i]])
    z_basis = np.linalg.svd(a_mat)[2][a_mat.shape[0]:].T
    sens = np.linalg.norm(z_basis @ np.linalg.inv(z_basis.T @ wh @ z_basis) @ z_basis.T, 2)
    return x, cost(x), kkt, np.abs(residual(x)).max(), res.nit, sens


def main():
    print("OpenSim", osim.GetVersionAndDate())
    path = os.path.join(OUT, "comak_planar_knee.osim")
    build_model(path)
    rows = []
    for deg in FLEXION_DEG:
        x, f, kkt, cons, nit, sens = solve(math.radians(deg))
        worst = check_against_opensim(path, math.radians(deg), x[6] * 1e-3, x[7] * 1e-3)
        assert worst < 1e-10, worst
        print("flex %5.1f deg: a %s u %s tx %.6f mm ty %.6f mm cost %.10g kkt %.1e |R| %.1e (%d it), sensitivity %.2e; "
              "closed form vs OpenSim %.1e" % (deg, np.array2string(x[:3], precision=6),
                                                np.array2string(x[3:6], precision=3, suppress_small=False),
                                                x[6], x[7], f, kkt, cons, nit, sens, worst))
        rows.append([deg] + list(x[:3]) + list(x[3:6]) + [x[6] * 1e-3, x[7] * 1e-3, f, kkt, cons, sens, worst])
    write(rows, "comak_planar_slsqp.csv")
    rows = []
    for deg in PHYSIOLOGICAL_DEG:
        x, f, kkt, cons, nit, sens = solve(math.radians(deg), physiological=True)
        print("physiological, flex %5.1f deg: a %s u %s cost %.10g kkt %.1e |R| %.1e (%d it), sensitivity %.2e"
              % (deg, np.array2string(x[:3], precision=6), np.array2string(x[3:6], precision=3), f, kkt, cons,
                 nit, sens))
        rows.append([deg] + list(x[:3]) + list(x[3:6]) + [x[6] * 1e-3, x[7] * 1e-3, f, kkt, cons, sens, 0.0])
    write(rows, "comak_planar_slsqp_physiological.csv")


def write(rows, name):
    with open(os.path.join(OUT, name), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["flexion_deg", "a_vasti", "a_rectus", "a_hamstring", "u_knee_flex", "u_knee_tx", "u_knee_ty",
                    "knee_tx_m", "knee_ty_m", "objective", "kkt_residual", "constraint_residual_max", "sensitivity",
                    "closed_form_vs_opensim"])
        for r in rows:
            w.writerow([repr(float(v)) for v in r])


if __name__ == "__main__":
    main()
