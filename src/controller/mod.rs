//! The controller behind `heli_controller.fmu`: PI + state feedback with a proportional-integral
//! disturbance observer (PI-SFB + PIO), or LQR full-state feedback, plus the gravity
//! feed-forward. Variable storage, parameter checks and the step; no FFI here.
//!
//! States: `z = [z_pitch, z_yaw]` (integrated tracking error), `xh = [pitch_hat, yaw_hat,
//! pitch_rate_hat, yaw_rate_hat]` (observer estimate), `dh = [d_p_hat, d_y_hat]` (estimated input
//! disturbance, V; estimated but not fed back). All start at 0. In `lqr` mode the controller
//! has no dynamics and these states stay at 0.
//!
//! Outputs: `u = [u_p, u_y]` from the active law ([`law`]), and the motor voltages
//! `V = u + u_ff(pitch)` with `u_ff` the gravity feed-forward of the nominal model at the
//! measured pitch (only when `gravity_ff` is true). The observer is driven by u, never by V.
//!
//! With `saturation` on ([`params::OutputLimit`]): `V = clamp(u + u_ff, +-V_max)` and the outputs
//! `u_p`, `u_y` become the limited `u_lim = V - u_ff`, which is also what drives the observer.
//! Which axes are limited is decided at each communication point from the inputs and states
//! there, and held over the step (as the plant holds V): a limited axis then integrates with
//! `u_lim` held and the back-calculation term on its integrator, exactly (matrix exponential of
//! [`state_space::limited_dynamics`]); a step with no limited axis is the unlimited step,
//! bit for bit.

mod continuous;
pub mod exact_step;
pub mod gains;
pub mod law;
pub mod params;
pub mod stability;
pub mod state_space;
mod step_cache;

use fmu_model::{
    Diagnostic, Model, ModelError, ModelInfo, Number, Values, ValuesMut, ValuesRef, VarKind,
};
use nalgebra::{DMatrix, SVector, Vector2, Vector4};

use crate::generated::heli_controller::{self as table, real};
use crate::plant::linear_model::linear_design_model;
use exact_step::{Discretization, LimitedDiscretization};
pub use gains::PiSfbGains;
pub use params::{ControllerParams, Mode, OutputLimit};
use state_space::{N_INPUTS, N_STATES};
use step_cache::StepCache;

type ControllerValues = Values<{ table::N_REAL }, { table::N_INTEGER }, { table::N_BOOLEAN }>;

/// Storage of the controller states s = [z; xh; dh], in the order of the state-space model.
const STATES: [usize; N_STATES] = [
    real::Z_PITCH,
    real::Z_YAW,
    real::PITCH_HAT,
    real::YAW_HAT,
    real::PITCH_RATE_HAT,
    real::YAW_RATE_HAT,
    real::D_P_HAT,
    real::D_Y_HAT,
];

/// The selections of limited axes with at least one axis limited, in the order of the cache.
const LIMITED_SELECTIONS: [[bool; 2]; 3] = [[true, false], [false, true], [true, true]];

#[derive(Debug, Clone)]
pub struct Controller {
    values: ControllerValues,
    /// Exact discretizations by step size and parameter generation. Derived from the values
    /// only (never part of an FMU state), rebuilt when either changes (parameters are fixed
    /// after initialization, but a restored FMU state or a reset may bring others).
    cache: StepCache<u64, Discretization>,
    /// Like `cache`, one per element of [`LIMITED_SELECTIONS`].
    limited_cache: [StepCache<u64, LimitedDiscretization>; 3],
    /// The continuous-time matrices of Model Exchange's derivatives (derived like the caches).
    continuous: Option<continuous::ContinuousDynamics>,
    /// The parameters as last read from the values. Every write from outside goes through
    /// `values_mut`, which drops it, or through `write_input_or_state`, which cannot change a
    /// parameter (the model itself writes only outputs and states); so after initialization a
    /// simulation reads its parameters once. Boxed so that lending them to a step moves a
    /// pointer, not the ~400 bytes of the parameters (see `with_params`).
    params_cache: Option<Box<ControllerParams>>,
    /// Counts the writes that may have changed a parameter (`values_mut`, a restored state):
    /// the key of the caches above, so that a lookup compares one number, not the whole
    /// parameter set.
    params_generation: u64,
}

impl Controller {
    pub fn params(&self) -> ControllerParams {
        let v = &self.values;
        ControllerParams::from_values(&v.real, &v.integer, &v.boolean)
    }

    /// Drop the cached parameters and start a new generation of the derived caches.
    fn parameters_may_change(&mut self) {
        self.params_cache = None;
        self.params_generation = self.params_generation.wrapping_add(1);
    }

    /// Runs `f` with [`params`](Self::params), from the cache while no parameter was written
    /// (`values_mut`). The caches keyed by `params_generation` hold only what was derived from
    /// these. The cache is put back unless `f` wrote a parameter.
    fn with_params<R>(&mut self, f: impl FnOnce(&mut Self, &ControllerParams) -> R) -> R {
        let p = match self.params_cache.take() {
            Some(p) => p,
            None => Box::new(self.params()),
        };
        let generation = self.params_generation;
        let result = f(self, &p);
        if self.params_generation == generation {
            self.params_cache = Some(p);
        }
        result
    }

    fn reference(&self) -> Vector2<f64> {
        let r = &self.values.real;
        Vector2::new(r[real::PITCH_REF], r[real::YAW_REF])
    }

    fn measured_state(&self) -> Vector4<f64> {
        let r = &self.values.real;
        Vector4::new(
            r[real::PITCH],
            r[real::YAW],
            r[real::PITCH_RATE],
            r[real::YAW_RATE],
        )
    }

    fn controller_state(&self) -> SVector<f64, N_STATES> {
        SVector::from_fn(|i, _| self.values.real[STATES[i]])
    }

    /// The held inputs of the controller dynamics, w = [r; y].
    fn held_inputs(&self) -> SVector<f64, N_INPUTS> {
        let (r, x) = (self.reference(), self.measured_state());
        SVector::from_column_slice(&[r[0], r[1], x[0], x[1]])
    }

    /// The controller output u (without feed-forward) of the active law.
    fn control_output(&self, p: &ControllerParams) -> Vector2<f64> {
        let (r, x) = (self.reference(), self.measured_state());
        let s = self.controller_state();
        match p.mode {
            Some(Mode::Lqr) => law::lqr(&p.k_lqr, &r, &x),
            // Not an item (cannot happen after validation): fall back to the default law.
            Some(Mode::PiSfbPio) | None => {
                let z = s.fixed_rows::<2>(0).into_owned();
                let xh = s.fixed_rows::<4>(2).into_owned();
                law::pi_sfb(
                    &p.gains,
                    &p.b,
                    &r,
                    &x.fixed_rows::<2>(0).into_owned(),
                    &z,
                    &xh,
                )
            }
        }
    }

    /// The gravity feed-forward at the measured pitch, or 0 when `gravity_ff` is off.
    fn feedforward(&self, p: &ControllerParams) -> Vector2<f64> {
        if p.gravity_ff {
            Vector2::from(p.nominal.gravity_feedforward(self.values.real[real::PITCH]))
        } else {
            Vector2::zeros()
        }
    }

    /// With the output limit on and at least one axis beyond its limit now: which axes are
    /// limited and the limited outputs `u_lim = clamp(u + u_ff) - u_ff` (held over the step).
    fn limited_axes(&self, p: &ControllerParams) -> Option<([bool; 2], Vector2<f64>)> {
        if !p.limit.enabled {
            return None;
        }
        let ff = self.feedforward(p);
        let v = self.control_output(p) + ff;
        let limited = [0, 1].map(|i| v[i] > p.limit.v_max[i] || v[i] < -p.limit.v_max[i]);
        (limited[0] || limited[1]).then(|| (limited, p.limit.clamp(v) - ff))
    }

    /// The exact limited step for `step`, the selection `limited` and the current parameters
    /// `p` (those of `params_generation`: from `with_params`).
    fn limited_discretization(
        &mut self,
        p: &ControllerParams,
        step: f64,
        limited: [bool; 2],
    ) -> Result<&LimitedDiscretization, String> {
        let slot = LIMITED_SELECTIONS
            .iter()
            .position(|s| *s == limited)
            .ok_or("internal: no axis is limited")?;
        self.limited_cache[slot].get_or_try_insert(step, &self.params_generation, || {
            let (f, g) = continuous::limited_matrices(p, limited);
            LimitedDiscretization::new_limited(&f, &g, step)
        })
    }

    /// The exact step for `step` with the current parameters `p` (those of `params_generation`:
    /// from `with_params`), from the cache if it matches.
    fn discretization(
        &mut self,
        p: &ControllerParams,
        step: f64,
    ) -> Result<&Discretization, String> {
        self.cache
            .get_or_try_insert(step, &self.params_generation, || {
                let (f, g) = state_space::controller_dynamics(&p.gains, &p.b, &p.nominal);
                Discretization::new(&f, &g, step)
            })
    }

    /// Write `u_p`, `u_y`, `V_p`, `V_y` from the current state and inputs (`update_outputs`).
    fn write_outputs(&mut self, p: &ControllerParams) {
        let mut u = self.control_output(p);
        let ff = self.feedforward(p);
        let mut v = u + ff;
        if p.limit.enabled {
            // Only here: without the limit, u stays the law's output bit for bit.
            v = p.limit.clamp(v);
            u = v - ff;
        }
        let r = &mut self.values.real;
        r[real::U_P] = u[0];
        r[real::U_Y] = u[1];
        r[real::V_P] = v[0];
        r[real::V_Y] = v[1];
    }

    /// Warnings for every eigenvalue with real part >= 0 of `matrix`, naming the system.
    fn stability_warnings(system: &str, matrix: DMatrix<f64>, out: &mut Vec<Diagnostic>) {
        match stability::non_stable_eigenvalues(matrix) {
            Ok(eigenvalues) => out.extend(eigenvalues.iter().map(|e| {
                Diagnostic::Warning(format!(
                    "{system} has the eigenvalue {} with real part >= 0: not asymptotically stable",
                    stability::format_eigenvalue(e)
                ))
            })),
            Err(why) => out.push(Diagnostic::Warning(format!(
                "the eigenvalues of {system} could not be computed: {why}"
            ))),
        }
    }
}

fn dynamic<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

impl Model for Controller {
    fn info() -> &'static ModelInfo {
        &table::INFO
    }

    fn new() -> Self {
        Controller {
            values: ControllerValues::from_start_values(&table::INFO),
            cache: StepCache::default(),
            limited_cache: Default::default(),
            continuous: None,
            params_cache: None,
            params_generation: 0,
        }
    }

    fn values(&self) -> ValuesRef<'_> {
        self.values.view()
    }

    fn values_mut(&mut self) -> ValuesMut<'_> {
        self.parameters_may_change();
        self.values.view_mut()
    }

    /// Inputs and states are not parameters: the cached parameters stay.
    fn write_input_or_state(&mut self, index: usize, value: f64) {
        self.values.real[index] = value;
    }

    /// Nominal parameters must make a valid plant model; unstable observer or closed-loop
    /// eigenvalues are warnings (a user may study an unstable design, such as the paper's
    /// printed gains, on purpose).
    fn validate(&self) -> Result<Vec<Diagnostic>, ModelError> {
        let p = self.params();
        p.nominal
            .validate()
            .map_err(|e| ModelError(format!("nominal model: {e}")))?;
        if p.limit.enabled {
            for (name, v) in [("V_p_max", p.limit.v_max[0]), ("V_y_max", p.limit.v_max[1])] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(ModelError(format!(
                        "saturation is on and {name} = {}: a voltage limit must be finite and >= 0",
                        Number(v)
                    )));
                }
            }
            if !(p.limit.t_aw.is_finite() && p.limit.t_aw >= 0.0) {
                return Err(ModelError(format!(
                    "saturation is on and T_aw = {}: the anti-windup time constant must be finite \
                     and >= 0 (0 switches the anti-windup off)",
                    Number(p.limit.t_aw)
                )));
            }
        }
        let mut warnings = Vec::new();
        let model = linear_design_model(&p.nominal);
        match p.mode {
            Some(Mode::PiSfbPio) => {
                let observer = state_space::observer_error_matrix(&p.gains, &model);
                Self::stability_warnings(
                    "the observer error dynamics [[A - Lp C, B], [-Li C, 0]]",
                    dynamic(&observer),
                    &mut warnings,
                );
                let closed_loop = state_space::pi_sfb_pio_loop(&p.gains, &p.b, &model, &model);
                Self::stability_warnings(
                    "the nominal closed loop (linear plant + PI-SFB + PIO, 12 states)",
                    dynamic(&closed_loop.a),
                    &mut warnings,
                );
            }
            Some(Mode::Lqr) => {
                let closed_loop = state_space::lqr_loop(&p.k_lqr, &model);
                Self::stability_warnings(
                    "the nominal LQR closed loop A - B K_lqr",
                    dynamic(&closed_loop.a),
                    &mut warnings,
                );
            }
            None => {
                let i = &self.values.integer;
                return Err(ModelError(
                    Mode::resolve(i[table::integer::MODE], i[table::integer::MODE_NUMBER])
                        .err()
                        .unwrap_or_default(),
                ));
            }
        }
        Ok(warnings)
    }

    fn reset_states(&mut self) {
        for i in STATES {
            self.values.real[i] = 0.0;
        }
    }

    fn update_outputs(&mut self) {
        self.with_params(|c, p| c.write_outputs(p));
    }

    fn update_derivatives(&mut self) {
        self.with_params(|c, p| c.write_derivatives(p));
    }

    fn directional_derivative(
        &self,
        unknowns: &[usize],
        knowns: &[usize],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), ModelError> {
        self.directional_derivative_at(unknowns, knowns, seed, out)
    }

    fn do_step(&mut self, _time: f64, step: f64) -> Result<(), ModelError> {
        self.with_params(|c, p| c.step_with(p, step))
    }

    fn values_restored(&mut self) {
        self.cache.clear();
        self.limited_cache.iter_mut().for_each(StepCache::clear);
        self.continuous = None;
        self.parameters_may_change();
    }
}

impl Controller {
    /// `Model::do_step` with the current parameters `p`.
    // The products take their matrices by reference, which clippy calls needless: by value,
    // `d.phi * s` copies the 8x8 Phi (512 bytes) into the product on every step (a `memcpy`
    // in the FMU's profile; the arithmetic is the same).
    #[allow(clippy::op_ref)]
    fn step_with(&mut self, p: &ControllerParams, step: f64) -> Result<(), ModelError> {
        if p.mode == Some(Mode::PiSfbPio) {
            let (s, w) = (self.controller_state(), self.held_inputs());
            let next = match self.limited_axes(p) {
                None => {
                    let d = self.discretization(p, step).map_err(ModelError)?;
                    &d.phi * &s + &d.gamma * &w
                }
                Some((limited, u_lim)) => {
                    let held = continuous::limited_inputs(&w, &u_lim);
                    let d = self
                        .limited_discretization(p, step, limited)
                        .map_err(ModelError)?;
                    &d.phi * &s + &d.gamma * &held
                }
            };
            if let Some(i) = next.iter().position(|v| !v.is_finite()) {
                return Err(ModelError(format!(
                    "{} became non-finite; the state is unchanged",
                    table::VARIABLES
                        .iter()
                        .find(|v| v.kind == VarKind::Real && v.index == STATES[i])
                        .map_or("a controller state", |v| v.name)
                )));
            }
            for (i, value) in STATES.iter().zip(next.iter()) {
                self.values.real[*i] = *value;
            }
        }
        // lqr: no controller dynamics. The outputs are left to `update_outputs`: the importer
        // sets new inputs before it reads them, so computing them here would be wasted.
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generated::heli_controller::controllermode as controllermode_values;
    use fmu_model::Causality;

    /// No parameter value (one at a time, including zero inertias and huge gains) makes any
    /// model method panic; failures are errors, and a failed step leaves the state unchanged.
    #[test]
    fn extreme_parameters_never_panic() {
        let extremes = [0.0, -1e300, 1e300, 1e-300, -1e8, 1e8];
        for v in table::VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Parameter && v.kind == VarKind::Real)
        {
            for x in extremes {
                for mode in [
                    controllermode_values::PI_SFB_PIO,
                    controllermode_values::LQR,
                ] {
                    let mut c = Controller::new();
                    c.values_mut().integer[table::integer::MODE] = mode;
                    c.values_mut().real[v.index] = x;
                    c.values_mut().real[real::PITCH] = 0.3;
                    c.values_mut().real[real::PITCH_REF] = 1.0;
                    let _ = c.validate();
                    c.reset_states();
                    c.update_outputs();
                    for h in [1e-3, 1e3] {
                        let before = c.values.clone();
                        if c.do_step(0.0, h).is_err() {
                            assert_eq!(c.values, before, "{} = {x}, h = {h}", v.name);
                        }
                    }
                }
            }
        }
    }

    /// A controller with only the pitch axis active (K1, Lp, Li = 0, no feed-forward) and the
    /// pitch reference `r`, measurement 0.
    fn pitch_only(r: f64, kp: f64, ki: f64, b: f64) -> Controller {
        let mut c = Controller::new();
        for v in table::VARIABLES.iter().filter(|v| {
            v.kind == VarKind::Real
                && ["K1[", "Lp[", "Li["]
                    .iter()
                    .any(|prefix| v.name.starts_with(prefix))
        }) {
            c.values_mut().real[v.index] = 0.0;
        }
        c.values_mut().boolean[table::boolean::GRAVITY_FF] = false;
        c.values_mut().real[real::KP_1] = kp;
        c.values_mut().real[real::KI_1] = ki;
        c.values_mut().real[real::B_1] = b;
        c.values_mut().real[real::PITCH_REF] = r;
        c.reset_states();
        c.update_outputs();
        c
    }

    /// Limits that are never reached change nothing, bit for bit (the unlimited step is used).
    #[test]
    fn unreached_limits_change_no_bit() {
        let mut free = Controller::new();
        free.values_mut().real[real::PITCH_REF] = 0.4;
        free.values_mut().real[real::YAW_REF] = -0.3;
        // The limits (unused while saturation is off) equal in both, so all reals can compare.
        free.values_mut().real[real::V_P_MAX] = 1e6;
        free.values_mut().real[real::V_Y_MAX] = 1e6;
        let mut limited = free.clone();
        limited.values_mut().boolean[table::boolean::SATURATION] = true;
        for c in [&mut free, &mut limited] {
            c.update_outputs();
            for k in 0..200 {
                c.values_mut().real[real::PITCH] = 0.001 * k as f64;
                c.do_step(k as f64 * 1e-3, 1e-3).unwrap();
            }
        }
        assert_eq!(free.values.real, limited.values.real);
    }

    /// A pitch axis held at its limit: u = kp (b r - y) + ki z exceeds V_p_max, so u_lim =
    /// V_p_max and z' = e + (u_lim - u) / (ki T_aw) = e + (u_lim - kp b r) / (ki T_aw) - z / T_aw
    /// (y = 0, e = r): z(t) = z_inf + (z(0) - z_inf) e^(-t / T_aw), z_inf = T_aw r +
    /// (u_lim - kp b r) / ki. Without anti-windup (T_aw = 0) z = r t, the plain integrator.
    #[test]
    fn back_calculation_matches_closed_form() {
        let (r, kp, ki, b, v_max, t_aw, h) = (2.0, 30.0, 40.0, 0.5, 5.0, 0.2, 0.01);
        for tracking in [true, false] {
            let mut c = pitch_only(r, kp, ki, b);
            c.values_mut().boolean[table::boolean::SATURATION] = true;
            c.values_mut().real[real::V_P_MAX] = v_max;
            c.values_mut().real[real::T_AW] = if tracking { t_aw } else { 0.0 };
            for k in 0..100 {
                c.do_step(k as f64 * h, h).unwrap();
                let t = (k + 1) as f64 * h;
                let z_inf = t_aw * r + (v_max - kp * b * r) / ki;
                let expected = if tracking {
                    z_inf * (1.0 - (-t / t_aw).exp())
                } else {
                    r * t
                };
                let z = c.values.real[real::Z_PITCH];
                assert!(
                    (z - expected).abs() < 1e-12,
                    "t = {t}: z = {z}, expected {expected}"
                );
                // Still limited (kp b r + ki z > v_max throughout), the output is the limit
                // (computed when read, as the FMI layer does).
                c.update_outputs();
                assert_eq!(c.values.real[real::V_P], v_max);
                assert_eq!(c.values.real[real::U_P], v_max);
            }
        }
    }

    /// The observer is driven by the limited output: with A's pitch row, the estimate of the
    /// pitch rate integrates B (3, 1) u_lim, not the unlimited u.
    #[test]
    fn observer_sees_the_limited_output() {
        let (r, kp, v_max, h) = (1.0, 50.0, 3.0, 1e-3);
        let mut c = pitch_only(r, kp, 0.0, 1.0);
        c.values_mut().boolean[table::boolean::SATURATION] = true;
        c.values_mut().real[real::V_P_MAX] = v_max;
        let mut free = pitch_only(r, kp, 0.0, 1.0);
        c.do_step(0.0, h).unwrap();
        free.do_step(0.0, h).unwrap();
        // One step from rest: the rate estimate is b33 u (1 - e^(a33 h)) / -a33 (exact).
        let model = linear_design_model(&c.params().nominal);
        let (a, b) = (model.a, model.b);
        let (a33, b31) = (a[(2, 2)], b[(2, 0)]);
        let rate = |u: f64| b31 * u * ((a33 * h).exp() - 1.0) / a33;
        let got = c.values.real[real::PITCH_RATE_HAT];
        assert!(
            (got - rate(v_max)).abs() < 1e-12,
            "{got} vs {}",
            rate(v_max)
        );
        let got_free = free.values.real[real::PITCH_RATE_HAT];
        assert!((got_free - rate(kp * r)).abs() < 1e-12, "{got_free}");
    }

    /// The parameter cache: a parameter written through `values_mut` after the outputs were
    /// computed takes effect at the next computation; an input written through
    /// `write_input_or_state` too; both against the law written out here.
    #[test]
    fn written_parameters_and_inputs_take_effect() {
        let (kp, r) = (30.0, 0.5);
        let mut c = pitch_only(r, kp, 0.0, 1.0);
        assert_eq!(c.values.real[real::U_P], kp * r);
        c.values_mut().real[real::KP_1] = 2.0 * kp;
        c.update_outputs();
        assert_eq!(c.values.real[real::U_P], 2.0 * kp * r);
        c.write_input_or_state(real::PITCH_REF, 2.0 * r);
        c.update_outputs();
        assert_eq!(c.values.real[real::U_P], 4.0 * kp * r);
        c.do_step(0.0, 1e-3).unwrap();
        c.values_mut().real[real::KP_1] = kp;
        c.update_outputs();
        let z = c.values.real[real::Z_PITCH];
        assert!(z > 0.0);
        assert_eq!(c.values.real[real::U_P], kp * 2.0 * r);
    }

    #[test]
    fn invalid_limits_are_errors_only_with_saturation_on() {
        for (vr, value) in [
            (real::V_P_MAX, -1.0),
            (real::V_Y_MAX, f64::NAN),
            (real::T_AW, -0.1),
        ] {
            let mut c = Controller::new();
            c.values_mut().real[vr] = value;
            assert!(c.validate().is_ok());
            c.values_mut().boolean[table::boolean::SATURATION] = true;
            assert!(c.validate().is_err());
        }
    }

    /// `ModelInfo::arrays` (what an FMI 3.0 layer declares with `<Dimension>`): the gain
    /// arrays of issue 14 and the setpoint weights, each element `NAME[i,j]` of the table at
    /// the row-major offset of its value reference. The plant has none.
    #[test]
    fn the_arrays_of_the_variable_table() {
        let arrays: Vec<(&str, &[usize], u32)> = Controller::info()
            .arrays
            .iter()
            .map(|a| (a.name, a.dimensions, a.first_vr))
            .collect();
        let expected: [(&str, &[usize], u32); 7] = [
            ("K1", &[2, 4], 100),
            ("kp", &[2], 110),
            ("ki", &[2], 112),
            ("Lp", &[4, 2], 120),
            ("Li", &[2, 2], 130),
            ("K_lqr", &[2, 4], 140),
            ("b", &[2], 150),
        ];
        assert_eq!(arrays, expected);
        for a in Controller::info().arrays {
            let names: Vec<String> = a
                .element_vrs()
                .map(|vr| Controller::info().variable(vr).unwrap().name.to_string())
                .collect();
            let expected: Vec<String> = match a.dimensions {
                [n] => (1..=*n).map(|i| format!("{}[{i}]", a.name)).collect(),
                [r, c] => (1..=*r)
                    .flat_map(|i| (1..=*c).map(move |j| format!("{}[{i},{j}]", a.name)))
                    .collect(),
                _ => unreachable!(),
            };
            assert_eq!(names, expected);
        }
        assert!(crate::plant::Plant::info().arrays.is_empty());
    }
}
