//! Solver tests on an analytic toy joint whose equilibria are known in closed form.

use super::*;
use crate::Ligament;
use crate::control::FrameTargets;
use nalgebra::{Matrix6, Vector3};

/// A congruent "dish" in joint coordinates: penetration `delta = g(q) - si` with
/// `g = c_aa aa^2 + c_ie ie^2 + c_ml ml^2 + c_ap ap^2`, energy `U = k delta_+^3 / 3` (a stiff
/// cubic well), contact only while `|ap| < extent`. `Q = -dU/dq = -k delta^2 grad(delta)`.
#[derive(Clone, Copy)]
struct Dish {
    k: f64,
    c: [f64; 6],
    extent: f64,
    with_energy: bool,
}

impl Dish {
    fn new() -> Self {
        // k in N/mm^2: 1500 N at 0.3 mm penetration. c in mm/rad^2 and 1/mm.
        Self {
            k: 1500.0 / 0.09,
            c: [0.0, 400.0, 50.0, 0.01, 0.02, 0.0],
            extent: 15.0,
            with_energy: true,
        }
    }

    fn delta(&self, q: &[f64; 6]) -> f64 {
        (1..5).map(|i| self.c[i] * q[i] * q[i]).sum::<f64>() - q[5]
    }
}

impl JointForceModel for Dish {
    fn evaluate(&mut self, q: &JointCoordinates) -> Result<ModelResponse, ScenarioError> {
        let qa = q.to_array();
        let delta = self.delta(&qa);
        let active = delta > 0.0 && qa[4].abs() < self.extent;
        let mut f = Vector6::zeros();
        let mut d = Matrix6::zeros();
        let mut energy = 0.0;
        if active {
            let mut grad = Vector6::zeros();
            let mut hess = Matrix6::zeros();
            for i in 1..5 {
                grad[i] = 2.0 * self.c[i] * qa[i];
                hess[(i, i)] = 2.0 * self.c[i];
            }
            grad[5] = -1.0;
            f = -grad * (self.k * delta * delta);
            d = -(grad * grad.transpose() * (2.0 * self.k * delta)
                + hess * (self.k * delta * delta));
            energy = self.k * delta.powi(3) / 3.0;
        }
        Ok(ModelResponse {
            generalized_force: f,
            derivative: d,
            energy: self.with_energy.then_some(energy),
            contact: if active {
                ContactState::InContact
            } else {
                ContactState::NoContact
            },
        })
    }
}

fn deg(v: f64) -> f64 {
    v.to_radians()
}

fn start() -> JointCoordinates {
    // Out of contact (si above the dish) and off-centre: the previous frame of a hard case.
    JointCoordinates::from_degrees_mm(30.0, 1.0, -3.0, 0.5, -1.0, 0.5)
}

fn assert_residual_within_tolerance(sol: &FrameSolution, opts: &SolverOptions) {
    for dof in Dof::ALL {
        assert!(
            sol.residual[dof.index()].abs() <= opts.tolerance(dof),
            "{dof:?}: {}",
            sol.residual[dof.index()]
        );
    }
}

#[test]
fn load_control_finds_the_closed_form_equilibrium() {
    // W = (0, F_y, F_z): at aa = ie = ml = 0 the generalized loads are Q_AP = F_y,
    // Q_SI = F_z, and zero in AA, IE, ML (derived in the module docs of control.rs), so
    // k delta^2 = -F_z and 2 c_ap ap k delta^2 = F_y: ap = F_y / (2 c_ap |F_z|) = 1 mm,
    // delta = sqrt(|F_z| / k) = 0.3 mm, si = c_ap ap^2 - delta.
    let mut dish = Dish::new();
    let (fy, fz) = (60.0, -1500.0);
    let frame = FrameTargets {
        loads: Wrench::new(Vector3::new(0.0, fy, fz), Vector3::zeros()),
        coordinates: JointCoordinates::from_degrees_mm(30.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };
    let opts = SolverOptions::default();
    let sol = solve_frame(&mut dish, &Scenario::lc(&frame), &start(), &opts).unwrap();
    assert_eq!(sol.status, FrameStatus::Converged, "{sol:?}");
    assert_residual_within_tolerance(&sol, &opts);
    let ap = fy / (2.0 * dish.c[4] * -fz);
    let delta = (-fz / dish.k).sqrt();
    let q = sol.coordinates;
    // Residual tolerance 1e-3 N over stiffnesses >= 60 N/mm (AP: 2 c_ap |F_z|) bounds the
    // coordinate error by ~2e-5 mm; 1e-4 leaves margin for the coupled DOFs.
    assert!((q.ap - ap).abs() < 1e-4, "ap {}", q.ap);
    assert!(
        (q.si - (dish.c[4] * ap * ap - delta)).abs() < 1e-4,
        "si {}",
        q.si
    );
    assert!(q.aa.abs() < deg(1e-4) && q.ie.abs() < deg(1e-4) && q.ml.abs() < 1e-3);
    assert_eq!(q.fe, deg(30.0));
    assert!(sol.iterations > 1 && sol.iterations < 100);
}

#[test]
fn residual_merit_alone_also_converges() {
    // A model without energy uses the residual-norm line search only; start in contact.
    let mut dish = Dish {
        with_energy: false,
        ..Dish::new()
    };
    let frame = FrameTargets {
        loads: Wrench::new(Vector3::new(0.0, 30.0, -1000.0), Vector3::zeros()),
        coordinates: JointCoordinates::from_degrees_mm(10.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };
    let opts = SolverOptions::default();
    let start = JointCoordinates::from_degrees_mm(10.0, 0.5, 1.0, 0.2, 0.0, -0.1);
    let sol = solve_frame(&mut dish, &Scenario::lc(&frame), &start, &opts).unwrap();
    assert_eq!(sol.status, FrameStatus::Converged, "{sol:?}");
    assert_residual_within_tolerance(&sol, &opts);
}

#[test]
fn free_direction_without_stiffness_is_regularised() {
    // A flat insert in ML (c_ml = 0): no ML stiffness anywhere; ML free and unloaded.
    let mut dish = Dish::new();
    dish.c[3] = 0.0;
    let frame = FrameTargets {
        loads: Wrench::new(Vector3::new(0.0, 0.0, -800.0), Vector3::zeros()),
        coordinates: JointCoordinates::from_degrees_mm(45.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };
    let opts = SolverOptions::default();
    let sol = solve_frame(&mut dish, &Scenario::lc(&frame), &start(), &opts).unwrap();
    assert_eq!(sol.status, FrameStatus::Converged, "{sol:?}");
    assert_residual_within_tolerance(&sol, &opts);
    // The ML load F_z sin(aa) vanishes once aa -> 0; ML then stays where the path left it,
    // within the steps taken (bounded by 0.5 mm each).
    assert!(sol.coordinates.ml.abs() < 0.5 * sol.iterations as f64 + 0.5);
}

#[test]
fn impossible_frame_reports_no_contact() {
    // Compressive load, but AP prescribed 30 mm anterior, off the 15 mm dish: nothing can carry
    // the load, the femur falls through empty space.
    let mut dish = Dish::new();
    let frame = FrameTargets {
        loads: Wrench::new(Vector3::new(0.0, 0.0, -1500.0), Vector3::zeros()),
        coordinates: JointCoordinates::from_degrees_mm(30.0, 0.0, 0.0, 0.0, 30.0, 0.0),
    };
    let opts = SolverOptions::default();
    let sol = solve_frame(&mut dish, &Scenario::dc(&frame), &start(), &opts).unwrap();
    assert_eq!(sol.status, FrameStatus::NoContact);
    assert!(!sol.is_converged());
    assert!(sol.residual[Dof::Si.index()].abs() > 1000.0);
    let err = sol.require_converged(&opts).unwrap_err().to_string();
    assert!(err.contains("no contact") && err.contains("SI"), "{err}");

    // A distracting load (femur pulled away, F_z > 0) has no contact equilibrium either.
    let pull = FrameTargets {
        loads: Wrench::new(Vector3::new(0.0, 0.0, 200.0), Vector3::zeros()),
        coordinates: JointCoordinates::from_degrees_mm(30.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };
    let start_in_contact = JointCoordinates::from_degrees_mm(30.0, 0.0, 0.0, 0.0, 0.0, -0.2);
    let sol = solve_frame(&mut dish, &Scenario::lc(&pull), &start_in_contact, &opts).unwrap();
    assert_eq!(sol.status, FrameStatus::NoContact);
}

/// Loads consistent with the kinematics `q`: the wrench whose generalized force balances the
/// dish's in every DOF, `J(q)^T W = -Q(q)`, solved with nalgebra's LU (an independent path
/// from the solver).
fn consistent_loads(dish: &Dish, q: &JointCoordinates) -> Wrench {
    let jac = q.jacobian();
    let mut jt = Matrix6::zeros();
    for i in 0..6 {
        let w = jac.angular[i];
        let v = jac.linear[i] - w.cross(&jac.origin);
        for c in 0..3 {
            jt[(i, c)] = v[c];
            jt[(i, c + 3)] = w[c];
        }
    }
    let mut copy = *dish;
    let q_model = copy.evaluate(q).unwrap().generalized_force;
    let w = jt.lu().solve(&(-q_model)).unwrap();
    Wrench::new(
        Vector3::new(w[0], w[1], w[2]),
        Vector3::new(w[3], w[4], w[5]),
    )
}

#[test]
fn ldcs_with_consistent_loads_keeps_ap_and_ie_on_target_with_no_spring_load() {
    let mut dish = Dish::new();
    // ml = 0 because ML is free (unloaded) under LDCS, so the dish's ML force must vanish.
    let mut target = JointCoordinates::from_degrees_mm(30.0, 0.5, 2.0, 0.0, 1.2, 0.0);
    target.si = dish.delta(&target.to_array()) + target.si - 0.3; // 0.3 mm penetration
    let frame = FrameTargets {
        loads: consistent_loads(&dish, &target),
        coordinates: target,
    };
    let opts = SolverOptions::default();
    let start = JointCoordinates::from_degrees_mm(30.0, 0.0, 1.0, 0.3, 0.8, target.si + 0.2);
    let sol = solve_frame(&mut dish, &Scenario::ldcs(&frame), &start, &opts).unwrap();
    assert_eq!(sol.status, FrameStatus::Converged, "{sol:?}");
    assert_residual_within_tolerance(&sol, &opts);
    let q = sol.coordinates;
    // The consistent pose is the equilibrium with zero spring deviation; residual tolerances
    // over the dish's AP (~60 N/mm) and IE stiffness bound the deviation far below these.
    assert!(
        (q.ap - target.ap).abs() < 1e-3,
        "ap {} vs {}",
        q.ap,
        target.ap
    );
    assert!(
        (q.ie - target.ie).abs() < deg(1e-3),
        "ie {} vs {}",
        q.ie,
        target.ie
    );
    // Spring loads: 280 N * (1e-3)^8 and below: zero to any printed precision.
    assert!(sol.spring_load[Dof::Ap.index()].abs() < 1e-6);
    assert!(sol.spring_load[Dof::Ie.index()].abs() < 1e-6);
}

#[test]
fn ldcs_spring_alone_pulls_a_stiffnessless_dof_inside_its_bound() {
    // Flat in AP (c_ap = 0), no AP load: only the m = 7 spring holds AP, and its tangent
    // stiffness vanishes at the target. Starting 0.8 mm off, Newton on F ~ D^8 converges
    // linearly; the residual criterion 1e-3 N stops at |D| <= (1e-3 / 280)^(1/8) = 0.21 mm.
    let mut dish = Dish::new();
    dish.c[4] = 0.0;
    let target = JointCoordinates::from_degrees_mm(20.0, 0.0, 0.0, 0.0, 2.0, -0.3);
    let frame = FrameTargets {
        loads: Wrench::new(Vector3::new(0.0, 0.0, -1500.0), Vector3::zeros()),
        coordinates: target,
    };
    let opts = SolverOptions::default();
    let start = JointCoordinates::from_degrees_mm(20.0, 0.0, 0.0, 0.0, 2.8, -0.3);
    let sol = solve_frame(&mut dish, &Scenario::ldcs(&frame), &start, &opts).unwrap();
    assert_eq!(sol.status, FrameStatus::Converged, "{sol:?}");
    assert_residual_within_tolerance(&sol, &opts);
    let dev = sol.coordinates.ap - target.ap;
    assert!(
        dev.abs() <= (1e-3f64 / 280.0).powf(1.0 / 8.0) + 1e-9,
        "{dev}"
    );
    assert!(sol.spring_load[Dof::Ap.index()].abs() <= opts.force_tolerance);
    // From zero deviation it does not move at all (zero load, zero stiffness, zero step).
    let sol0 = solve_frame(&mut dish, &Scenario::ldcs(&frame), &sol.coordinates, &opts).unwrap();
    assert_eq!(sol0.coordinates.ap, sol.coordinates.ap);
}

#[test]
fn lc_then_dc_with_the_lc_kinematics_reproduces_the_loads() {
    let mut dish = Dish::new();
    let loads = Wrench::from_newton_and_newton_metres([5.0, 45.0, -1800.0], [0.0, 1.5, -2.0]);
    let frame = FrameTargets {
        loads,
        coordinates: JointCoordinates::from_degrees_mm(40.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };
    let opts = SolverOptions::default();
    let lc = solve_frame(&mut dish, &Scenario::lc(&frame), &start(), &opts).unwrap();
    assert_eq!(lc.status, FrameStatus::Converged, "{lc:?}");

    let replay = FrameTargets {
        loads,
        coordinates: lc.coordinates,
    };
    let dc = solve_frame(&mut dish, &Scenario::dc(&replay), &start(), &opts).unwrap();
    assert_eq!(dc.status, FrameStatus::Converged, "{dc:?}");
    // Kinematics: dc solves SI, AA, ML from the same equations lc satisfied; the two
    // solutions differ by residual tolerances over stiffness (< 1e-4 mm or deg here).
    let (a, b) = (lc.coordinates.to_array(), dc.coordinates.to_array());
    for i in 0..6 {
        assert!((a[i] - b[i]).abs() < 1e-4, "dof {i}: {} vs {}", a[i], b[i]);
    }
    // Loads: the reaction holding AP and IE under dc equals the generalized load lc applied,
    // J^T W at the same pose, up to the two solves' residuals (1e-3 N, 1e-2 N*mm) plus the
    // stiffness times the kinematic difference: 10x the tolerance.
    let applied = loads.generalized_force(&dc.coordinates.jacobian());
    for dof in [Dof::Ap, Dof::Ie] {
        let i = dof.index();
        assert!(
            (dc.reaction[i] - applied[i]).abs() < 10.0 * opts.tolerance(dof),
            "{dof:?}: reaction {} vs applied {}",
            dc.reaction[i],
            applied[i]
        );
    }
    assert!(applied[Dof::Ap.index()].abs() > 10.0 && applied[Dof::Ie.index()].abs() > 100.0);
}

#[test]
fn ligament_restraint_balances_a_load() {
    // A dish plus a taut ligament: the combined model converges; the ligament's pull enters the
    // AP equilibrium (a load-free AP would otherwise sit at ap = 0).
    let dish = Dish::new();
    let law = crate::ligament::BlankevoortLaw::new(2000.0, 0.06).unwrap();
    let lig = Ligament::with_reference_strain(
        law,
        Vector3::new(0.0, -20.0, 5.0),
        Vector3::new(0.0, -40.0, -20.0),
        0.04,
        &JointCoordinates::from_degrees_mm(30.0, 0.0, 0.0, 0.0, 0.0, -0.3),
    )
    .unwrap();
    let mut model = Combined {
        first: dish,
        second: vec![lig],
    };
    let frame = FrameTargets {
        loads: Wrench::new(Vector3::new(0.0, 0.0, -1500.0), Vector3::zeros()),
        coordinates: JointCoordinates::from_degrees_mm(30.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };
    let opts = SolverOptions::default();
    let sol = solve_frame(&mut model, &Scenario::lc(&frame), &start(), &opts).unwrap();
    assert_eq!(sol.status, FrameStatus::Converged, "{sol:?}");
    assert_residual_within_tolerance(&sol, &opts);
    assert!(
        sol.coordinates.ap < -0.01,
        "the ligament pulls the femur posteriorly"
    );
}

/// A linear SI spring `Q_si = -k (si - s0)` that reports 0.45 of its true stiffness and an
/// "energy" that falls at every evaluation, whatever the pose: the two ways a merit can mislead
/// (a derivative that is too soft, as across a kink of a meshed contact, and an energy merit that
/// does not see the residual, as with the linearised work of a non-conservative load).
struct MisleadingSpring {
    k: f64,
    s0: f64,
    evaluations: f64,
}

impl JointForceModel for MisleadingSpring {
    fn evaluate(&mut self, q: &JointCoordinates) -> Result<ModelResponse, ScenarioError> {
        self.evaluations += 1.0;
        let mut f = Vector6::zeros();
        let mut d = Matrix6::zeros();
        f[Dof::Si.index()] = -self.k * (q.si - self.s0);
        d[(Dof::Si.index(), Dof::Si.index())] = -0.45 * self.k;
        Ok(ModelResponse {
            generalized_force: f,
            derivative: d,
            energy: Some(-1e3 * self.evaluations),
            contact: ContactState::NotApplicable,
        })
    }
}

#[test]
fn energy_merit_cannot_keep_a_newton_two_cycle_going() {
    // With 0.45 of the true stiffness, every Newton step overshoots by 1/0.45 = 2.2x: si
    // oscillates about s0 with residuals growing by 1.2x per step. Accepting steps on the energy
    // merit alone (here always "decreasing") would keep that oscillation going, as the 2-cycles
    // seen on meshed conforming contact (issue 5). After ENERGY_ONLY_STEPS such steps without a
    // new best residual, only the residual merit accepts, and the backtracking line search
    // brings si to the equilibrium s0 (closed form).
    let mut spring = MisleadingSpring {
        k: 1000.0,
        s0: 1.0,
        evaluations: 0.0,
    };
    let mut scenario = Scenario::new([Control::Displacement(0.0); 6]);
    scenario.set(Dof::Si, Control::Free);
    let start = JointCoordinates {
        si: 0.9,
        ..JointCoordinates::default()
    };
    let opts = SolverOptions::default();
    let sol = solve_frame(&mut spring, &scenario, &start, &opts).unwrap();
    assert!(
        sol.is_converged(),
        "{:?} after {}",
        sol.status,
        sol.iterations
    );
    assert!((sol.coordinates.si - 1.0).abs() < opts.force_tolerance / 1000.0);
    // Each round of 3 energy-only steps (residual x 1.2^3) and one halved step (x 0.11) cuts the
    // residual about 5x: 5 decades in about 7 rounds of 4-5 iterations. Without the watchdog
    // the residual grows until the iteration budget runs out.
    assert!(sol.iterations <= 40, "{} iterations", sol.iterations);
}
