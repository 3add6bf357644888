//! The controller in continuous time, as Model Exchange sees it: the derivative of the state
//! s = [z; xh; dh] and the analytic partial derivatives of the outputs and of s'.
//!
//! One set of equations: s' is `F s + G w` with the matrices (F, G) of
//! [`state_space::controller_dynamics`], whose exact integral over a communication step is the
//! Co-Simulation step; with the output limit on and an axis beyond its limit it is
//! `F_S s + G_S [w; u_lim]` of [`state_space::limited_dynamics`], the equations the
//! Co-Simulation step integrates on a limited step.
//!
//! The output limit in continuous time: which axes are limited is decided at every evaluation
//! from the current states and inputs (Co-Simulation decides it at each communication point
//! and holds it, with `u_lim`, over the step). The right-hand side stays continuous across
//! the limit (there `u_lim = u`, so the back-calculation term and the observer's input agree
//! on both sides): a kink that a variable-step solver crosses by its error control, no event.
//! The two interfaces differ only on steps in which an axis enters or leaves its limit, by
//! O(h) (the Co-Simulation switches at the next communication point).
//!
//! Partial derivatives on the limit itself are the one-sided ones from inside (unlimited), as
//! for the plant's amplifier clamp.

use nalgebra::{SMatrix, SVector, Vector2};

use super::state_space::{
    self, InputMatrix, LimitedInputMatrix, N_INPUTS, N_LIMITED_INPUTS, N_STATES, StateMatrix,
};
use super::{Controller, ControllerParams, LIMITED_SELECTIONS, Mode, STATES};
use crate::generated::heli_controller::real;
use fmu_model::ModelError;

/// The continuous-time matrices of one parameter set: (F, G) and, built when first needed,
/// (F_S, G_S) of each element of [`LIMITED_SELECTIONS`].
#[derive(Debug, Clone)]
pub(super) struct ContinuousDynamics {
    /// The `params_generation` of the controller they were built for.
    generation: u64,
    unlimited: (StateMatrix, InputMatrix),
    limited: [Option<(StateMatrix, LimitedInputMatrix)>; 3],
}

/// The inputs of the controller in the order of the Jacobian's first columns: the references,
/// the measured angles (w = [r; y], the held inputs of the dynamics) and the measured rates
/// (only the LQR reads them).
const INPUTS: [usize; 6] = [
    real::PITCH_REF,
    real::YAW_REF,
    real::PITCH,
    real::YAW,
    real::PITCH_RATE,
    real::YAW_RATE,
];
/// Columns of the Jacobian: the six inputs, then the eight states.
const N_KNOWNS: usize = 6 + N_STATES;
/// Column of the measured pitch (the feed-forward's argument).
const PITCH_COLUMN: usize = 2;

type Row = SVector<f64, N_KNOWNS>;

/// Every partial derivative at one point: of the outputs u (the law, limited), V, and of s'.
struct Jacobian {
    u: SMatrix<f64, 2, N_KNOWNS>,
    v: SMatrix<f64, 2, N_KNOWNS>,
    ds: SMatrix<f64, N_STATES, N_KNOWNS>,
}

impl Controller {
    /// The continuous-time matrices of the current parameters `p` (from `with_params`),
    /// rebuilt when a parameter may have changed.
    fn continuous_dynamics(&mut self, p: &ControllerParams) -> &mut ContinuousDynamics {
        let generation = self.params_generation;
        if self
            .continuous
            .as_ref()
            .is_none_or(|c| c.generation != generation)
        {
            self.continuous = Some(ContinuousDynamics {
                generation,
                unlimited: state_space::controller_dynamics(&p.gains, &p.b, &p.nominal),
                limited: [None; 3],
            });
        }
        self.continuous
            .as_mut()
            .expect("the continuous dynamics were just built")
    }

    /// (F_S, G_S) of the selection `limited` (at least one axis) for `p`, from the cache.
    fn cached_limited_matrices(
        &mut self,
        p: &ControllerParams,
        limited: [bool; 2],
    ) -> (StateMatrix, LimitedInputMatrix) {
        let slot = LIMITED_SELECTIONS
            .iter()
            .position(|s| *s == limited)
            .unwrap_or(LIMITED_SELECTIONS.len() - 1);
        let dynamics = self.continuous_dynamics(p);
        *dynamics.limited[slot].get_or_insert_with(|| limited_matrices(p, limited))
    }

    /// s' at the current states and inputs: zero in lqr mode (no controller dynamics).
    pub(super) fn state_derivative(&mut self, p: &ControllerParams) -> SVector<f64, N_STATES> {
        if p.mode != Some(Mode::PiSfbPio) {
            return SVector::zeros();
        }
        let (s, w) = (self.controller_state(), self.held_inputs());
        match self.limited_axes(p) {
            None => {
                let (f, g) = self.continuous_dynamics(p).unlimited;
                f * s + g * w
            }
            Some((limited, u_lim)) => {
                let (f, g) = self.cached_limited_matrices(p, limited);
                f * s + g * limited_inputs(&w, &u_lim)
            }
        }
    }

    /// Writes the derivative variables `der(z_pitch)` ... `der(d_y_hat)`.
    pub(super) fn write_derivatives(&mut self, p: &ControllerParams) {
        let ds = self.state_derivative(p);
        let derivatives = Controller::info_states().map(|(_, derivative)| derivative);
        for (index, value) in derivatives.zip(ds.iter()) {
            self.values.real[index] = *value;
        }
    }

    /// The storage of each state and of its derivative variable, in the order of s.
    fn info_states() -> impl Iterator<Item = (usize, usize)> {
        use fmu_model::Model;
        Controller::info()
            .states
            .iter()
            .map(|s| (s.state, s.derivative))
    }

    /// All partial derivatives at the current point (the matrices built afresh: a Jacobian is
    /// not on any hot path, and this keeps it a function of the values alone).
    fn jacobian(&self, p: &ControllerParams) -> Jacobian {
        let mut du = SMatrix::<f64, 2, N_KNOWNS>::zeros();
        match p.mode {
            Some(Mode::Lqr) => {
                // u = -K (x - [r; 0]): d/dr = K's first two columns, d/dx = -K.
                for i in 0..2 {
                    for j in 0..2 {
                        du[(i, j)] = p.k_lqr[(i, j)];
                    }
                    for j in 0..4 {
                        du[(i, 2 + j)] = -p.k_lqr[(i, j)];
                    }
                }
            }
            Some(Mode::PiSfbPio) | None => {
                // u = Kp (b .* r - y) + Ki z - K1 xh.
                for i in 0..2 {
                    du[(i, i)] = p.gains.kp[i] * p.b[i];
                    du[(i, 2 + i)] = -p.gains.kp[i];
                    du[(i, 6 + i)] = p.gains.ki[i];
                    for j in 0..4 {
                        du[(i, 8 + j)] = -p.gains.k1[(i, j)];
                    }
                }
            }
        }
        let ff_slope = if p.gravity_ff {
            Vector2::from(
                p.nominal
                    .gravity_feedforward_slope(self.values.real[real::PITCH]),
            )
        } else {
            Vector2::zeros()
        };
        let mut dff = SMatrix::<f64, 2, N_KNOWNS>::zeros();
        dff.set_column(PITCH_COLUMN, &ff_slope);
        let limited = self.limited_axes(p);
        let selection = limited.map_or([false; 2], |(l, _)| l);
        // V = clamp(u + u_ff): a limited axis is constant; the output u = V - u_ff.
        let mut dv = du + dff;
        let mut du_out = du;
        for (i, &on_limit) in selection.iter().enumerate() {
            if on_limit {
                dv.set_row(i, &Row::zeros().transpose());
                du_out.set_row(i, &(-dff.row(i)));
            }
        }
        let mut ds = SMatrix::<f64, N_STATES, N_KNOWNS>::zeros();
        if p.mode == Some(Mode::PiSfbPio) {
            let (f, g_w) = match limited {
                None => state_space::controller_dynamics(&p.gains, &p.b, &p.nominal),
                Some((on, _)) => {
                    let (f, g) = limited_matrices(p, on);
                    // u_lim of a limited axis is +-V_max - u_ff(pitch); the columns of the
                    // other axes of G_S are zero.
                    let g_lim = g.fixed_columns::<2>(N_INPUTS).into_owned();
                    let mut g_w = g.fixed_columns::<N_INPUTS>(0).into_owned();
                    let d_ulim = -ff_slope;
                    g_w.set_column(PITCH_COLUMN, &(g_w.column(PITCH_COLUMN) + g_lim * d_ulim));
                    (f, g_w)
                }
            };
            ds.fixed_columns_mut::<N_INPUTS>(0).copy_from(&g_w);
            ds.fixed_columns_mut::<N_STATES>(6).copy_from(&f);
        }
        Jacobian {
            u: du_out,
            v: dv,
            ds,
        }
    }

    /// `out[i] = sum_j d(unknowns[i]) / d(knowns[j]) seed[j]` (storage indices; the FMI layer
    /// checked that the unknowns are outputs, states or derivatives and the knowns inputs or
    /// states).
    pub(super) fn directional_derivative_at(
        &self,
        unknowns: &[usize],
        knowns: &[usize],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), ModelError> {
        let p = self.params();
        let jac = self.jacobian(&p);
        let column = |known: usize| -> Result<usize, ModelError> {
            INPUTS
                .iter()
                .position(|&k| k == known)
                .or_else(|| STATES.iter().position(|&k| k == known).map(|j| 6 + j))
                .ok_or_else(|| {
                    ModelError(format!(
                        "no partial derivative with respect to Real #{known} (not an input or a state)"
                    ))
                })
        };
        let derivatives: Vec<usize> = Controller::info_states().map(|(_, d)| d).collect();
        let row = |unknown: usize| -> Result<Row, ModelError> {
            let pick = |m: &SMatrix<f64, 2, N_KNOWNS>, i: usize| m.row(i).transpose();
            Ok(match unknown {
                real::U_P => pick(&jac.u, 0),
                real::U_Y => pick(&jac.u, 1),
                real::V_P => pick(&jac.v, 0),
                real::V_Y => pick(&jac.v, 1),
                u => {
                    if let Some(i) = derivatives.iter().position(|&d| d == u) {
                        jac.ds.row(i).transpose()
                    } else if let Some(i) = STATES.iter().position(|&s| s == u) {
                        let mut unit = Row::zeros();
                        unit[6 + i] = 1.0;
                        unit
                    } else {
                        return Err(ModelError(format!(
                            "no partial derivative of Real #{u} (not a state, output or derivative)"
                        )));
                    }
                }
            })
        };
        let columns = knowns
            .iter()
            .map(|&k| column(k))
            .collect::<Result<Vec<_>, _>>()?;
        for (slot, &unknown) in out.iter_mut().zip(unknowns) {
            let r = row(unknown)?;
            *slot = columns.iter().zip(seed).map(|(&j, &dv)| r[j] * dv).sum();
        }
        Ok(())
    }
}

/// (F_S, G_S) of the selection `limited` for `p`, with the back-calculation gains of its
/// anti-windup: the equations of a limited step in both interfaces.
pub(super) fn limited_matrices(
    p: &ControllerParams,
    limited: [bool; 2],
) -> (StateMatrix, LimitedInputMatrix) {
    let tracking = p.limit.tracking_gains(&p.gains.ki);
    state_space::limited_dynamics(&p.gains, &p.b, &p.nominal, limited, &tracking)
}

/// [w; u_lim], the held inputs of the limited dynamics.
pub(super) fn limited_inputs(
    w: &SVector<f64, N_INPUTS>,
    u_lim: &Vector2<f64>,
) -> SVector<f64, N_LIMITED_INPUTS> {
    SVector::from_fn(|i, _| {
        if i < N_INPUTS {
            w[i]
        } else {
            u_lim[i - N_INPUTS]
        }
    })
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;

    use fmu_model::Model;
    use nalgebra::Vector4;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::generated::heli_controller::{self as table, boolean, controllermode};
    use crate::ode;
    use crate::plant::linear_model::linear_design_model;

    /// The default controller with `saturation`, the limits `v_max` and random states and
    /// inputs (angles within +-1 rad, rates +-3 rad/s, states of the size they reach).
    fn random_point(
        rng: &mut ChaCha8Rng,
        mode: i32,
        saturation: bool,
        v_max: [f64; 2],
    ) -> Controller {
        let mut c = Controller::new();
        c.values_mut().integer[table::integer::MODE] = mode;
        c.values_mut().boolean[boolean::SATURATION] = saturation;
        c.values_mut().real[real::V_P_MAX] = v_max[0];
        c.values_mut().real[real::V_Y_MAX] = v_max[1];
        for (k, scale) in INPUTS.iter().zip([1.0, 1.0, 1.0, 1.0, 3.0, 3.0]) {
            c.values_mut().real[*k] = scale * rng.random_range(-1.0..1.0);
        }
        for k in STATES {
            c.values_mut().real[k] = 0.5 * rng.random_range(-1.0..1.0);
        }
        c
    }

    /// s' written directly from the documented equations (model description, module docs of
    /// `state_space`), not through the matrices F, G: z' = r - y + S Kaw (u_lim - u),
    /// xh' = A xh + B u_obs + Lp (y - C xh) + B dh, dh' = Li (y - C xh), u_obs = u_lim on the
    /// limited axes and u elsewhere.
    fn documented_derivative(c: &Controller) -> SVector<f64, N_STATES> {
        let p = c.params();
        let r = &c.values.real;
        let m = linear_design_model(&p.nominal);
        let rf = Vector2::new(r[real::PITCH_REF], r[real::YAW_REF]);
        let y = Vector2::new(r[real::PITCH], r[real::YAW]);
        let z = Vector2::new(r[real::Z_PITCH], r[real::Z_YAW]);
        let xh = Vector4::new(
            r[real::PITCH_HAT],
            r[real::YAW_HAT],
            r[real::PITCH_RATE_HAT],
            r[real::YAW_RATE_HAT],
        );
        let dh = Vector2::new(r[real::D_P_HAT], r[real::D_Y_HAT]);
        let g = &p.gains;
        let u =
            g.kp.component_mul(&(p.b.component_mul(&rf) - y)) + g.ki.component_mul(&z) - g.k1 * xh;
        let ff = Vector2::from(p.nominal.gravity_feedforward(y[0]));
        let mut u_obs = u;
        let mut back = Vector2::zeros();
        if p.limit.enabled {
            for i in 0..2 {
                let v = u[i] + ff[i];
                let v_lim = v.max(-p.limit.v_max[i]).min(p.limit.v_max[i]);
                if v_lim != v {
                    u_obs[i] = v_lim - ff[i];
                    let kaw = if p.limit.t_aw > 0.0 {
                        1.0 / (g.ki[i] * p.limit.t_aw)
                    } else {
                        0.0
                    };
                    back[i] = kaw * (u_obs[i] - u[i]);
                }
            }
        }
        let innovation = y - m.c * xh;
        let dz = rf - y + back;
        let dxh = m.a * xh + m.b * u_obs + g.lp * innovation + m.b * dh;
        let ddh = g.li * innovation;
        SVector::from_iterator(dz.iter().chain(dxh.iter()).chain(ddh.iter()).copied())
    }

    #[test]
    fn derivatives_are_the_documented_equations() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut limited_points = 0;
        for k in 0..400 {
            let saturation = k % 2 == 1;
            // Tight limits so that about half of the saturated points are limited.
            let mut c = random_point(
                &mut rng,
                controllermode::PI_SFB_PIO,
                saturation,
                [14.0, 4.0],
            );
            let p = c.params();
            limited_points += usize::from(c.limited_axes(&p).is_some());
            c.update_derivatives();
            let expected = documented_derivative(&c);
            let got = SVector::<f64, N_STATES>::from_fn(|i, _| {
                c.values.real[Controller::info().states[i].derivative]
            });
            for i in 0..N_STATES {
                let scale = expected[i].abs().max(1.0);
                assert!(
                    (got[i] - expected[i]).abs() < 1e-12 * scale,
                    "point {k}, s'[{i}]: {} vs {}",
                    got[i],
                    expected[i]
                );
            }
        }
        assert!(limited_points > 100, "{limited_points} limited points");
        // lqr: no controller dynamics.
        let mut c = random_point(&mut rng, controllermode::LQR, true, [1.0, 1.0]);
        c.update_derivatives();
        assert!(
            Controller::info()
                .states
                .iter()
                .all(|s| c.values.real[s.derivative] == 0.0)
        );
    }

    /// The state vector of Model Exchange is s = [z; xh; dh], each with its der() variable.
    #[test]
    fn the_state_table_is_z_xh_dh() {
        let states: Vec<usize> = Controller::info().states.iter().map(|s| s.state).collect();
        assert_eq!(states, STATES);
        for s in Controller::info().states {
            let state = Controller::info().real_at(s.state).unwrap().name;
            let derivative = Controller::info().real_at(s.derivative).unwrap();
            assert_eq!(derivative.name, format!("der({state})"));
            assert!(derivative.computed_derivative);
        }
    }

    /// x' as a function of s alone, for the integrators of the tests (inputs held).
    fn me_rhs(c: &Controller) -> impl Fn(&[f64; N_STATES]) -> [f64; N_STATES] + '_ {
        let cell = RefCell::new(c.clone());
        move |s| {
            let mut c = cell.borrow_mut();
            for (k, v) in STATES.iter().zip(s) {
                c.write_input_or_state(*k, *v);
            }
            let d = c.with_params(|c, p| c.state_derivative(p));
            std::array::from_fn(|i| d[i])
        }
    }

    fn state_of(c: &Controller) -> [f64; N_STATES] {
        STATES.map(|k| c.values.real[k])
    }

    /// Without the limit, a Co-Simulation step is the exact solution of s' = F s + G w: RK4 of
    /// Model Exchange's derivative function with 1e-5 s substeps agrees to 1e-10 relative.
    /// (The observer's poles are fast: with 1e-4 s substeps RK4's truncation error is 1e-9,
    /// at 1e-5 s 1e-13; what is left, up to 2e-12 over the 5,000 substeps of 50 ms, is the
    /// rounding of the substeps. A wrong term in either would show at 1e-3 or more.)
    #[test]
    fn the_cs_step_integrates_the_me_derivative_function() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let substep = 1e-5;
        for _ in 0..20 {
            let c = random_point(&mut rng, controllermode::PI_SFB_PIO, false, [24.0, 15.0]);
            for h in [1e-3, 0.05] {
                let mut cs = c.clone();
                cs.do_step(0.0, h).unwrap();
                let me = ode::integrate(me_rhs(&c), &state_of(&c), h, substep);
                for (a, b) in state_of(&cs).iter().zip(me) {
                    assert!(
                        (a - b).abs() < 1e-10 * b.abs().max(1.0),
                        "h = {h}: {a} vs {b}"
                    );
                }
            }
        }
    }

    /// With the limit, the two interfaces differ only where an axis enters or leaves its limit
    /// inside a step, by O(h): the default controller with the references at 1 rad and the
    /// measurements held at 0 winds its integrators into the 24 V / 15 V limits within 2 s.
    /// The largest difference over 2 s shrinks about tenfold per tenfold smaller h.
    #[test]
    fn with_the_limit_cs_approaches_me_as_h_shrinks() {
        let mut c = Controller::new();
        c.values_mut().boolean[boolean::SATURATION] = true;
        c.values_mut().real[real::PITCH_REF] = 1.0;
        c.values_mut().real[real::YAW_REF] = 1.0;
        c.update_outputs();
        let t_end: f64 = 2.0;
        // Model Exchange, integrated finely: RK4 with 2e-6 s substeps (a kink crossed by small
        // steps), sampled every 10 ms.
        let sample: f64 = 0.01;
        let mut me = vec![state_of(&c)];
        let mut s = state_of(&c);
        for _ in 0..(t_end / sample).round() as usize {
            s = ode::integrate(me_rhs(&c), &s, sample, 2e-6);
            me.push(s);
        }
        let mut entered = false;
        let mut deviations = Vec::new();
        for h in [1e-3, 1e-4, 1e-5] {
            let mut cs = c.clone();
            let per_sample = (sample / h).round() as usize;
            let mut worst: f64 = 0.0;
            for expected in me.iter().skip(1) {
                for _ in 0..per_sample {
                    cs.do_step(0.0, h).unwrap();
                }
                let p = cs.params();
                entered |= cs.limited_axes(&p).is_some();
                for (a, b) in state_of(&cs).iter().zip(expected) {
                    worst = worst.max((a - b).abs());
                }
            }
            deviations.push(worst);
        }
        assert!(entered, "the limit was never reached");
        println!("max |s_CS - s_ME| over {t_end} s for h = 1e-3, 1e-4, 1e-5: {deviations:?}");
        // First order: the deviation shrinks with h, and deviation / h stays within a factor
        // of 10 over two decades (the lag of the Co-Simulation's switch is a fraction of h
        // that depends on where the switch falls in the grid).
        assert!(deviations.windows(2).all(|d| d[1] < d[0]), "{deviations:?}");
        let per_h: Vec<f64> = deviations
            .iter()
            .zip([1e-3, 1e-4, 1e-5])
            .map(|(d, h)| d / h)
            .collect();
        let (lo, hi) = per_h.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
        assert!(hi / lo < 10.0, "deviation / h: {per_h:?}");
    }

    /// Every partial derivative against central differences of the outputs and derivatives,
    /// in both modes, with and without the limit (points on both sides of it) and the
    /// feed-forward on and off.
    #[test]
    fn directional_derivatives_match_central_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        let unknowns: Vec<usize> = [real::U_P, real::U_Y, real::V_P, real::V_Y]
            .into_iter()
            .chain(STATES)
            .chain(Controller::info().states.iter().map(|s| s.derivative))
            .collect();
        let knowns: Vec<usize> = INPUTS.into_iter().chain(STATES).collect();
        let evaluate = |c: &Controller| -> Vec<f64> {
            let mut c = c.clone();
            c.update_outputs();
            c.update_derivatives();
            unknowns.iter().map(|&u| c.values.real[u]).collect()
        };
        for k in 0..120 {
            let mode = [controllermode::PI_SFB_PIO, controllermode::LQR][k % 2];
            let mut c = random_point(&mut rng, mode, k % 3 != 0, [14.0, 4.0]);
            c.values_mut().boolean[boolean::GRAVITY_FF] = k % 5 != 0;
            let mut jac = vec![0.0; unknowns.len()];
            for &known in &knowns {
                c.directional_derivative(&unknowns, &[known], &[1.0], &mut jac)
                    .unwrap();
                let h = 1e-6;
                let at = |delta: f64| {
                    let mut q = c.clone();
                    q.values_mut().real[known] += delta;
                    evaluate(&q)
                };
                let (plus, minus) = (at(h), at(-h));
                let (base, plus_half) = (evaluate(&c), at(h / 2.0));
                for i in 0..unknowns.len() {
                    let fd = (plus[i] - minus[i]) / (2.0 * h);
                    // A point within h of the limit has a one-sided difference: compare with
                    // the forward difference from the point instead.
                    let forward = (plus_half[i] - base[i]) / (h / 2.0);
                    let tol = 1e-6 * jac[i].abs().max(1.0);
                    assert!(
                        (jac[i] - fd).abs() < tol || (jac[i] - forward).abs() < tol,
                        "point {k}: d{}/d{} = {} vs {fd}",
                        unknowns[i],
                        known,
                        jac[i]
                    );
                }
            }
            // A seed combines the columns linearly.
            let seed: Vec<f64> = knowns.iter().map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut combined = vec![0.0; unknowns.len()];
            c.directional_derivative(&unknowns, &knowns, &seed, &mut combined)
                .unwrap();
            let mut expected = vec![0.0; unknowns.len()];
            for (j, &known) in knowns.iter().enumerate() {
                let mut column = vec![0.0; unknowns.len()];
                c.directional_derivative(&unknowns, &[known], &[1.0], &mut column)
                    .unwrap();
                for i in 0..unknowns.len() {
                    expected[i] += column[i] * seed[j];
                }
            }
            for i in 0..unknowns.len() {
                assert!((combined[i] - expected[i]).abs() < 1e-9 * expected[i].abs().max(1.0));
            }
        }
        let c = Controller::new();
        let mut d = [0.0];
        assert!(
            c.directional_derivative(&[real::KP_1], &[real::PITCH], &[1.0], &mut d)
                .is_err()
        );
        assert!(
            c.directional_derivative(&[real::U_P], &[real::KP_1], &[1.0], &mut d)
                .is_err()
        );
    }

    /// Without the limit, s' is linear in [w; s], so each column of its Jacobian is the
    /// documented equations' s' at that unit vector minus s' at zero (both written out in
    /// `documented_derivative`, not through F and G).
    #[test]
    fn unlimited_jacobian_is_the_documented_linear_map() {
        let mut c = Controller::new();
        c.values_mut().boolean[boolean::GRAVITY_FF] = false;
        let p = c.params();
        let jac = c.jacobian(&p);
        let knowns: Vec<usize> = INPUTS.into_iter().chain(STATES).collect();
        let at = |unit: Option<usize>| {
            let mut q = c.clone();
            for &k in &knowns {
                q.values_mut().real[k] = 0.0;
            }
            if let Some(k) = unit {
                q.values_mut().real[k] = 1.0;
            }
            documented_derivative(&q)
        };
        let zero = at(None);
        for (j, &known) in knowns.iter().enumerate() {
            let column = at(Some(known)) - zero;
            for i in 0..N_STATES {
                let scale = column[i].abs().max(1.0);
                assert!(
                    (jac.ds[(i, j)] - column[i]).abs() < 1e-12 * scale,
                    "d s'[{i}] / d #{known}: {} vs {}",
                    jac.ds[(i, j)],
                    column[i]
                );
            }
        }
    }
}
