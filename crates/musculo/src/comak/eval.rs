//! The equations of motion of one COMAK frame as generalized-force residuals, and their
//! Jacobian with respect to the unknowns (activations, reserve controls, secondary coordinates).
//!
//! For each constrained coordinate `c` (the primary ones, then the secondary ones):
//!
//! `R_c = sum_m a_m F_m r_mc + sum_r u_r F_r [c_r = c] + Q_lig,c + Q_spring,c + Q_contact,c
//!        + Q_damp,c - tau_c`
//!
//! with `r_mc` the moment arm of muscle `m` about `c` (exact, from the path code), `F_m` its
//! maximum isometric force (with `ComakOptions::physiological_muscles`, `F_m f_L cos(alpha)`
//! at the rigid-tendon fibre length, and the passive `F_m f_PE cos(alpha) r_mc` added), `F_r`
//! a reserve's optimal force, `tau` the generalized force that inertia, gravity and the
//! external loads require ([`crate::inverse_dynamics`]) at the
//! measured primary and prescribed accelerations and zero secondary acceleration, and
//! `Q_damp,c = -c_damp (q_c - q_c,prev) / dt` COMAK's damping on the secondary coordinates.
//! `R = 0` is the model's equation of motion `M q'' + C - G - Q_ext = Q_model`: the primary
//! accelerations equal the measured ones and the secondary ones vanish.
//!
//! Jacobian: the activation and reserve columns are exact (`F_m r_mc`, `F_r`). The secondary
//! columns use the contact crate's exact 6x6 wrench derivative chained with the relative twist
//! Jacobian (`-T^T D T`), the exact ligament tangent stiffness `dF/dL r r^T` from the exact moment
//! arms; the change of the moment arms with the secondary coordinates (the second derivative of
//! a wrapped path's length), the change of the twist Jacobian and of the inverse-dynamics
//! forces are central differences of exact first derivatives (step `FD_STEP`).

use nalgebra::DMatrix;

use crate::contact::{ArticularContactCache, ArticularContactForces, ArticularContactModel};
use crate::error::{MusculoError, Result};
use crate::external_loads::ExternalLoads;
use crate::inverse_dynamics::generalized_forces;
use crate::kinematics::Kinematics;
use crate::model::Model;
use crate::muscle_curves::RigidTendonFiber;
use crate::path::{OpenSimWrapping, length_and_moment_arms};
use arthro_scenarios::BlankevoortLaw;

/// Central-difference step of the secondary coordinates (rad, or m for translations).
pub(crate) const FD_STEP: f64 = 1e-6;

/// A reserve (or any non-muscle coordinate actuator) of the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Reserve {
    /// Name (`knee_flex_r_reserve`).
    pub name: String,
    /// The coordinate it acts on.
    pub coordinate: usize,
    /// Optimal force (N or N m per unit control).
    pub optimal_force: f64,
    /// Control bounds.
    pub control_range: [f64; 2],
}

/// One ligament with its law.
#[derive(Debug, Clone)]
pub(crate) struct LigamentTerm {
    pub path: usize,
    pub slack_length: f64,
    pub law: BlankevoortLaw,
}

/// Per model path, the coordinates that can change its length: those of joints on the way to
/// the ground of some but not all of the path's bodies, and those moving its points.
pub(crate) fn path_coordinates(model: &Model) -> Result<Vec<Vec<usize>>> {
    let kin0 = Kinematics::new(model, &model.default_coordinates())?;
    let paths = model
        .paths
        .iter()
        .map(|p| {
            let mut bodies: Vec<usize> = p
                .points
                .iter()
                .map(|pt| model.frames[pt.frame].body)
                .collect();
            bodies.extend(
                p.wraps
                    .iter()
                    .map(|w| model.frames[model.wrap_objects[w.wrap_object].frame].body),
            );
            let chains: Vec<&[usize]> = bodies.iter().map(|&b| kin0.chain(b)).collect();
            let mut coords = Vec::new();
            for ch in &chains {
                for &j in *ch {
                    if chains.iter().all(|c| c.contains(&j)) {
                        continue;
                    }
                    for &c in &model.joints[j].coordinates {
                        if !coords.contains(&c) {
                            coords.push(c);
                        }
                    }
                }
            }
            for pt in &p.points {
                if let crate::model::PathPointKind::Moving { components } = &pt.kind {
                    for (_, c) in components.iter().flatten() {
                        if !coords.contains(c) {
                            coords.push(*c);
                        }
                    }
                }
            }
            coords.sort_unstable();
            coords
        })
        .collect();
    Ok(paths)
}

/// The model's ligaments that apply force, each with its Blankevoort law, in model order.
pub(crate) fn ligament_terms(model: &Model) -> Result<Vec<LigamentTerm>> {
    model
        .ligaments
        .iter()
        .filter(|l| l.applies_force)
        .map(|l| {
            let law =
                arthro_scenarios::BlankevoortLaw::new(l.linear_stiffness, l.transition_strain)
                    .and_then(|law| law.with_damping(l.damping_coefficient))
                    .map_err(|e| {
                        MusculoError::InvalidInput(format!("ligament `{}`: {e}", l.name))
                    })?;
            if l.slack_length <= 0.0 || l.slack_length.is_nan() {
                return Err(MusculoError::InvalidInput(format!(
                    "ligament `{}`: slack length {} must be positive",
                    l.name, l.slack_length
                )));
            }
            Ok(LigamentTerm {
                path: l.path,
                slack_length: l.slack_length,
                law,
            })
        })
        .collect::<Result<Vec<_>>>()
}

/// The model's articular contact forces that apply force, ready to evaluate.
pub(crate) fn contact_models(model: &Model) -> Result<Vec<ArticularContactModel>> {
    model
        .contacts
        .iter()
        .filter(|c| c.applies_force)
        .map(|c| ArticularContactModel::from_model(model, &c.name))
        .collect::<Result<Vec<_>>>()
}

/// Everything of the model that does not change from frame to frame.
#[derive(Debug)]
pub(crate) struct Evaluator<'m> {
    pub model: &'m Model,
    pub loads: Option<&'m ExternalLoads>,
    /// Constrained coordinates: primary, then secondary.
    pub cons: Vec<usize>,
    pub n_primary: usize,
    /// Model coordinate of each secondary unknown.
    pub secondary: Vec<usize>,
    /// Per secondary: COMAK damping (N s/m or N m s/rad per unit of `comak_damping`).
    pub damping: Vec<f64>,
    /// Muscles (indices into `model.muscles`) and their maximum isometric forces.
    pub muscles: Vec<usize>,
    pub muscle_force: Vec<f64>,
    /// Millard's active force-length and passive force at the rigid-tendon fibre length
    /// (`ComakOptions::physiological_muscles`); otherwise `a F_max`.
    pub physiological_muscles: bool,
    pub reserves: Vec<Reserve>,
    pub ligaments: Vec<LigamentTerm>,
    /// Per model path: the coordinates that can change its length.
    pub path_coords: Vec<Vec<usize>>,
    pub contacts: Vec<ArticularContactModel>,
    /// Row of each model coordinate among the constrained ones.
    pub row_of: Vec<Option<usize>>,
}

/// The state of a frame apart from the unknowns.
#[derive(Debug, Clone)]
pub(crate) struct FrameState {
    pub time: f64,
    /// All coordinates (the secondary entries are overwritten by the unknowns).
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    /// Secondary values at the previous frame (the damping's reference).
    pub s_prev: Vec<f64>,
    /// Time step of the damping and of the secondary speeds, s; `None`: static (the settle
    /// step: no damping, zero secondary speeds).
    pub dt: Option<f64>,
    /// Apply the external loads.
    pub with_loads: bool,
}

/// The geometric part of an evaluation at one secondary pose.
#[derive(Debug, Clone)]
pub(crate) struct Geometry {
    /// `R` without the muscle and reserve terms (N or N m per constrained coordinate).
    pub base: Vec<f64>,
    /// `F_m r_mc`: constrained rows x muscles (`F_m f_L cos(alpha)` with physiological
    /// muscles).
    pub muscle_arms: DMatrix<f64>,
    /// Per muscle, the tendon force per unit activation and the passive tendon force (N).
    pub muscle_active_force: Vec<f64>,
    pub muscle_passive_force: Vec<f64>,
    /// The muscles' passive generalized forces, per constrained row (also in `base`).
    pub muscle_passive: Vec<f64>,
    /// Ligament moment arms, constrained rows x ligaments.
    pub ligament_arms: DMatrix<f64>,
    /// Ligament path lengths (m).
    pub ligament_length: Vec<f64>,
    /// Ligament tensions (N).
    pub ligament_force: Vec<f64>,
    /// `d tension / d strain` and `d tension / d strain rate` (N, N s).
    pub ligament_slope: Vec<(f64, f64)>,
    /// Inertia, gravity and external loads, per constrained row.
    pub tau: Vec<f64>,
    /// Contact results (with the relative twist Jacobian and the wrench derivative when asked).
    pub contact: Vec<ContactEval>,
}

/// One contact pair's evaluation.
#[derive(Debug, Clone)]
pub(crate) struct ContactEval {
    pub forces: ArticularContactForces,
    /// `d(F, M)/d twist` (casting frame, N and N mm per rad and per mm) and `T` (6 x coords).
    pub derivative: Option<(nalgebra::Matrix6<f64>, nalgebra::Matrix6xX<f64>)>,
}

impl<'m> Evaluator<'m> {
    /// Ligaments, contacts, springs and gravity, and the muscles (COMAK's `a F_max` along the
    /// path) when `with_muscles`, without reserves, external loads or COMAK damping, on the
    /// constrained coordinates `primary` then `secondary` (model coordinate indices).
    pub fn passive(
        model: &'m Model,
        primary: &[usize],
        secondary: &[usize],
        with_muscles: bool,
    ) -> Result<Self> {
        let mut cons = primary.to_vec();
        cons.extend(secondary);
        let mut row_of = vec![None; model.coordinates.len()];
        for (r, &c) in cons.iter().enumerate() {
            row_of[c] = Some(r);
        }
        let muscles: Vec<usize> = (0..model.muscles.len())
            .filter(|&m| with_muscles && model.muscles[m].applies_force)
            .collect();
        Ok(Self {
            model,
            loads: None,
            cons,
            n_primary: primary.len(),
            secondary: secondary.to_vec(),
            damping: vec![0.0; secondary.len()],
            muscle_force: muscles
                .iter()
                .map(|&m| model.muscles[m].max_isometric_force)
                .collect(),
            muscles,
            reserves: Vec::new(),
            ligaments: ligament_terms(model)?,
            path_coords: path_coordinates(model)?,
            // COMAK's force `a F_max`: the sweep holds the muscles at a constant activation.
            physiological_muscles: false,
            contacts: contact_models(model)?,
            row_of,
        })
    }

    /// Number of constrained rows.
    pub fn rows(&self) -> usize {
        self.cons.len()
    }

    /// The full coordinate vectors at secondary values `s`.
    fn coordinates(&self, st: &FrameState, s: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (mut q, mut qd, mut qdd) = (st.q.clone(), st.qd.clone(), st.qdd.clone());
        for (k, &c) in self.secondary.iter().enumerate() {
            q[c] = s[k];
            qd[c] = st.dt.map_or(0.0, |dt| (s[k] - st.s_prev[k]) / dt);
            qdd[c] = 0.0;
        }
        if st.dt.is_none() {
            qd.iter_mut().for_each(|v| *v = 0.0);
            qdd.iter_mut().for_each(|v| *v = 0.0);
        }
        (q, qd, qdd)
    }

    /// Everything but the contacts at `s` (contacts are added by [`Self::geometry`]).
    fn paths_and_dynamics(&self, st: &FrameState, s: &[f64]) -> Result<(Kinematics<'_>, Geometry)> {
        let (q, qd, qdd) = self.coordinates(st, s);
        let kin = Kinematics::new(self.model, &q)?;
        let m = self.rows();
        let loads = match (st.with_loads, self.loads) {
            (true, Some(l)) => l.at(st.time, &kin),
            _ => Vec::new(),
        };
        let tau_all = generalized_forces(&kin, &qd, &qdd, &loads);
        let tau: Vec<f64> = self.cons.iter().map(|&c| tau_all[c]).collect();
        let mut base: Vec<f64> = tau.iter().map(|t| -t).collect();
        let arms_of = |path: usize| -> (f64, Vec<f64>, f64) {
            let coords = &self.path_coords[path];
            let (eval, arms) =
                length_and_moment_arms(&kin, &self.model.paths[path], coords, &OpenSimWrapping);
            let mut rows = vec![0.0; m];
            let mut speed = 0.0;
            for (a, &c) in arms.iter().zip(coords) {
                speed -= a * qd[c];
                if let Some(r) = self.row_of[c] {
                    rows[r] = *a;
                }
            }
            (eval.length, rows, speed)
        };
        let nm = self.muscles.len();
        let mut muscle_arms = DMatrix::zeros(m, nm);
        let (mut muscle_active_force, mut muscle_passive_force) = (vec![0.0; nm], vec![0.0; nm]);
        let mut muscle_passive = vec![0.0; m];
        for (k, &mi) in self.muscles.iter().enumerate() {
            let (length, rows, _) = arms_of(self.model.muscles[mi].path);
            let (active, passive) = if self.physiological_muscles {
                let f = RigidTendonFiber::new(&self.model.muscles[mi], length);
                let along = self.muscle_force[k] * f.cos_pennation;
                (along * f.active_multiplier, along * f.passive_multiplier)
            } else {
                (self.muscle_force[k], 0.0)
            };
            muscle_active_force[k] = active;
            muscle_passive_force[k] = passive;
            for r in 0..m {
                muscle_arms[(r, k)] = rows[r] * active;
                muscle_passive[r] += rows[r] * passive;
                base[r] += rows[r] * passive;
            }
        }
        let nl = self.ligaments.len();
        let mut ligament_arms = DMatrix::zeros(m, nl);
        let mut ligament_force = vec![0.0; nl];
        let mut ligament_length = vec![0.0; nl];
        let mut ligament_slope = vec![(0.0, 0.0); nl];
        for (k, lig) in self.ligaments.iter().enumerate() {
            let (length, rows, speed) = arms_of(lig.path);
            let strain = (length - lig.slack_length) / lig.slack_length;
            let rate = speed / lig.slack_length;
            let f = lig.law.total_force(strain, rate);
            let (he, hr) = (1e-8, 1e-6);
            let de = (lig.law.total_force(strain + he, rate)
                - lig.law.total_force(strain - he, rate))
                / (2.0 * he);
            let dr = (lig.law.total_force(strain, rate + hr)
                - lig.law.total_force(strain, rate - hr))
                / (2.0 * hr);
            ligament_force[k] = f;
            ligament_length[k] = length;
            ligament_slope[k] = (de, dr);
            for r in 0..m {
                ligament_arms[(r, k)] = rows[r];
                base[r] += f * rows[r];
            }
        }
        for sp in &self.model.springs {
            if let Some(r) = self.row_of[sp.coordinate] {
                base[r] += -sp.stiffness * (q[sp.coordinate] - sp.rest_length)
                    - sp.viscosity * qd[sp.coordinate];
            }
        }
        if let Some(dt) = st.dt {
            for (k, &c) in self.secondary.iter().enumerate() {
                if let Some(r) = self.row_of[c] {
                    base[r] -= self.damping[k] * (s[k] - st.s_prev[k]) / dt;
                }
            }
        }
        Ok((
            kin,
            Geometry {
                base,
                muscle_arms,
                muscle_active_force,
                muscle_passive_force,
                muscle_passive,
                ligament_arms,
                ligament_length,
                ligament_force,
                ligament_slope,
                tau,
                contact: Vec::new(),
            },
        ))
    }

    /// The geometric evaluation at `s`, contacts included (with their derivatives when
    /// `derivative`).
    pub fn geometry(
        &self,
        st: &FrameState,
        s: &[f64],
        caches: &mut [ArticularContactCache],
        derivative: bool,
    ) -> Result<Geometry> {
        let (kin, mut g) = self.paths_and_dynamics(st, s)?;
        for (pair, cache) in self.contacts.iter().zip(caches.iter_mut()) {
            let ce = if derivative {
                let (f, d, t) = pair.evaluate_with_derivative(&kin, cache)?;
                ContactEval {
                    forces: f,
                    derivative: Some((d, t)),
                }
            } else {
                ContactEval {
                    forces: pair.evaluate(&kin, cache)?,
                    derivative: None,
                }
            };
            for (r, &c) in self.cons.iter().enumerate() {
                g.base[r] += ce.forces.generalized_forces[c];
            }
            g.contact.push(ce);
        }
        Ok(g)
    }

    /// The residual at activations `a`, reserve controls `u` (the geometry at `s` given).
    pub fn residual(&self, g: &Geometry, a: &[f64], u: &[f64]) -> Vec<f64> {
        let mut r = g.base.clone();
        for (k, &ak) in a.iter().enumerate() {
            for (i, ri) in r.iter_mut().enumerate() {
                *ri += ak * g.muscle_arms[(i, k)];
            }
        }
        for (res, &uk) in self.reserves.iter().zip(u) {
            if let Some(i) = self.row_of[res.coordinate] {
                r[i] += uk * res.optimal_force;
            }
        }
        r
    }

    /// `dR/ds` (rows x secondaries, per rad or per m) at `s` with activations `a`; `g` is the
    /// geometry at `s` with contact derivatives.
    pub fn secondary_jacobian(
        &self,
        st: &FrameState,
        s: &[f64],
        a: &[f64],
        g: &Geometry,
    ) -> Result<DMatrix<f64>> {
        let m = self.rows();
        let ns = self.secondary.len();
        let mut j = DMatrix::zeros(m, ns);
        let h = FD_STEP;
        for k in 0..ns {
            let (mut sp, mut sm) = (s.to_vec(), s.to_vec());
            sp[k] += h;
            sm[k] -= h;
            let (kp, gp) = self.paths_and_dynamics(st, &sp)?;
            let (km, gm) = self.paths_and_dynamics(st, &sm)?;
            let row_k = self.row_of[self.secondary[k]];
            for r in 0..m {
                // Inertia, gravity and loads (central differences).
                let mut v = -(gp.tau[r] - gm.tau[r]) / (2.0 * h);
                // Muscles: a d(F r)/ds, and the passive forces' d(F_p r)/ds (both central
                // differences of exact moment arms times the curves).
                for (mi, &am) in a.iter().enumerate() {
                    v += am * (gp.muscle_arms[(r, mi)] - gm.muscle_arms[(r, mi)]) / (2.0 * h);
                }
                v += (gp.muscle_passive[r] - gm.muscle_passive[r]) / (2.0 * h);
                // Ligaments: F dr/ds + r dF/ds, dF/ds = F'(strain) dL/ds / L0 (+ rate term).
                for (li, lig) in self.ligaments.iter().enumerate() {
                    let f = g.ligament_force[li];
                    v += f * (gp.ligament_arms[(r, li)] - gm.ligament_arms[(r, li)]) / (2.0 * h);
                    if let Some(rk) = row_k {
                        let dl = -g.ligament_arms[(rk, li)];
                        let (de, dr) = g.ligament_slope[li];
                        let rate_term = st.dt.map_or(0.0, |dt| dr * dl / dt);
                        let df = (de * dl + rate_term) / lig.slack_length;
                        v += df * g.ligament_arms[(r, li)];
                    }
                }
                j[(r, k)] = v;
            }
            // Contacts: -(T^T D T_k + dT/ds_k^T W) / 1000 (the wrench in N and N mm, the twist
            // in rad and mm).
            for (pair, ce) in self.contacts.iter().zip(&g.contact) {
                let Some((d, t)) = &ce.derivative else {
                    continue;
                };
                let w = {
                    let r = &ce.forces.in_casting_frame;
                    nalgebra::Vector6::new(
                        r.force.x, r.force.y, r.force.z, r.moment.x, r.moment.y, r.moment.z,
                    )
                };
                // The twist is (omega, v) and the wrench (F, M): omega pairs with M, v with F.
                let c = self.secondary[k];
                let dw = d * t.column(c);
                let tp = pair.relative_twist_jacobian(&kp);
                let tm = pair.relative_twist_jacobian(&km);
                for (r, &cr) in self.cons.iter().enumerate() {
                    let tc = t.column(cr);
                    let dtc = (tp.column(cr) - tm.column(cr)) / (2.0 * h);
                    let pair_dot = |tw: &nalgebra::Vector6<f64>, wr: &nalgebra::Vector6<f64>| {
                        tw[0] * wr[3]
                            + tw[1] * wr[4]
                            + tw[2] * wr[5]
                            + tw[3] * wr[0]
                            + tw[4] * wr[1]
                            + tw[5] * wr[2]
                    };
                    let tc6 = nalgebra::Vector6::from_iterator(tc.iter().copied());
                    let dtc6 = nalgebra::Vector6::from_iterator(dtc.iter().copied());
                    j[(r, k)] -= (pair_dot(&tc6, &dw) + pair_dot(&dtc6, &w)) / 1000.0;
                }
            }
            // Springs and COMAK damping (exact).
            if let Some(rk) = row_k {
                let c = self.secondary[k];
                for sp in self.model.springs.iter().filter(|sp| sp.coordinate == c) {
                    j[(rk, k)] -= sp.stiffness + st.dt.map_or(0.0, |dt| sp.viscosity / dt);
                }
                if let Some(dt) = st.dt {
                    j[(rk, k)] -= self.damping[k] / dt;
                }
            }
        }
        Ok(j)
    }
}
