//! The helicopter plant model behind `heli_plant.fmu`: variable storage, parameter checks and
//! the step, on top of the equations in [`dynamics`]. No FFI here.
//!
//! Continuous states (Model Exchange): `[pitch, yaw, pitch_rate, yaw_rate]`, with the
//! derivatives `[pitch_rate, yaw_rate, pitch_acc, yaw_acc]` (declared in the model
//! description). The derivative function is [`dynamics::rhs`]; the Co-Simulation step
//! integrates exactly that function.
//!
//! No events are needed (`numberOfEventIndicators = 0`): the amplifier clamp is a static
//! saturation of an input, so x' stays continuous in time whenever the inputs are (a kink, not
//! a jump, which a variable-step solver crosses by its error control; the importer owns the
//! inputs and their discontinuities), and `linear` and `saturation` are fixed parameters that
//! cannot change during a simulation.

pub mod dynamics;
pub mod linear_model;

use fmu_model::{Diagnostic, Model, ModelError, ModelInfo, Number, Values, ValuesMut, ValuesRef};

use crate::generated::heli_plant::{self as table, boolean, real};
use crate::ode;
pub use crate::params::HeliParams;

/// Storage of the physical parameters, in the order of [`HeliParams::NAMES`].
const PARAMETERS: [usize; 11] = fmu_model::positions(&real::NAMES, HeliParams::NAMES);

/// Longest RK4 substep of the nonlinear model, s. See `ode.rs` for the accuracy this gives.
pub const MAX_SUBSTEP: f64 = 1e-3;

type PlantValues = Values<{ table::N_REAL }, { table::N_INTEGER }, { table::N_BOOLEAN }>;

#[derive(Debug, Clone)]
pub struct Plant {
    values: PlantValues,
}

impl Plant {
    pub fn params(&self) -> HeliParams {
        HeliParams::from_storage(&self.values.real, &PARAMETERS)
    }

    pub fn state(&self) -> [f64; 4] {
        let r = &self.values.real;
        [
            r[real::PITCH],
            r[real::YAW],
            r[real::PITCH_RATE],
            r[real::YAW_RATE],
        ]
    }

    fn linear(&self) -> bool {
        self.values.boolean[boolean::LINEAR]
    }

    /// x' at state `x` with the current inputs and parameters.
    pub fn derivatives_at(&self, x: &[f64; 4]) -> [f64; 4] {
        dynamics::rhs(&self.params(), x, self.effective_voltages(), self.linear())
    }

    /// d(clamp(V) + d)/dV for the pitch and the yaw voltage: 0 where the clamp is active
    /// (|V| > V_max), else 1 (on the limit itself the clamp is the identity, and its one-sided
    /// derivative from inside is taken).
    fn voltage_slopes(&self) -> [f64; 2] {
        let r = &self.values.real;
        let on = self.values.boolean[boolean::SATURATION];
        let slope = |v: f64, max: f64| if on && v.abs() > max { 0.0 } else { 1.0 };
        [
            slope(r[real::V_P], r[real::V_P_MAX]),
            slope(r[real::V_Y], r[real::V_Y_MAX]),
        ]
    }

    /// Voltages acting on the motors: clamp(V) + d, the clamp only with `saturation` on.
    pub fn effective_voltages(&self) -> [f64; 2] {
        let r = &self.values.real;
        let (mut vp, mut vy) = (r[real::V_P], r[real::V_Y]);
        if self.values.boolean[boolean::SATURATION] {
            // max/min rather than f64::clamp, which panics if a limit were ever negative.
            vp = vp.max(-r[real::V_P_MAX]).min(r[real::V_P_MAX]);
            vy = vy.max(-r[real::V_Y_MAX]).min(r[real::V_Y_MAX]);
        }
        [vp + r[real::D_P], vy + r[real::D_Y]]
    }
}

impl Model for Plant {
    fn info() -> &'static ModelInfo {
        &table::INFO
    }

    fn new() -> Self {
        Plant {
            values: PlantValues::from_start_values(&table::INFO),
        }
    }

    fn values(&self) -> ValuesRef<'_> {
        self.values.view()
    }

    fn values_mut(&mut self) -> ValuesMut<'_> {
        self.values.view_mut()
    }

    fn validate(&self) -> Result<Vec<Diagnostic>, ModelError> {
        self.params().validate().map_err(ModelError)?;
        let mut warnings = Vec::new();
        let r = &self.values.real;
        if self.values.boolean[boolean::SATURATION]
            && (r[real::V_P_MAX] == 0.0 || r[real::V_Y_MAX] == 0.0)
        {
            warnings.push(Diagnostic::Warning(
                "saturation is on with a zero voltage limit: that motor is switched off".into(),
            ));
        }
        Ok(warnings)
    }

    fn reset_states(&mut self) {
        let r = &mut self.values.real;
        r[real::PITCH] = r[real::PITCH_START];
        r[real::YAW] = r[real::YAW_START];
        r[real::PITCH_RATE] = r[real::PITCH_RATE_START];
        r[real::YAW_RATE] = r[real::YAW_RATE_START];
    }

    /// The outputs are the states themselves (no `update_outputs`); the derivative variables
    /// `pitch_acc`, `yaw_acc` (pitch_rate and yaw_rate are states) for the current state.
    fn update_derivatives(&mut self) {
        let d = self.derivatives_at(&self.state());
        self.values.real[real::PITCH_ACC] = d[2];
        self.values.real[real::YAW_ACC] = d[3];
    }

    fn directional_derivative(
        &self,
        unknowns: &[usize],
        knowns: &[usize],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), ModelError> {
        const STATES: [usize; 4] = [real::PITCH, real::YAW, real::PITCH_RATE, real::YAW_RATE];
        let jac = dynamics::jacobian(
            &self.params(),
            &self.state(),
            self.effective_voltages(),
            self.linear(),
        );
        let slopes = self.voltage_slopes();
        // Row of an unknown: a state is its own value (a unit row), an acceleration a row of
        // the Jacobian. Column of a known: a state, or a voltage through its clamp.
        let entry = |unknown: usize, known: usize| -> Result<f64, ModelError> {
            let row = match unknown {
                real::PITCH_ACC => 2,
                real::YAW_ACC => 3,
                u if STATES.contains(&u) => return Ok(if known == u { 1.0 } else { 0.0 }),
                u => {
                    return Err(ModelError(format!(
                        "no partial derivative of Real #{u} (not a state, output or derivative)"
                    )));
                }
            };
            Ok(match known {
                real::V_P => jac.b[row][0] * slopes[0],
                real::V_Y => jac.b[row][1] * slopes[1],
                real::D_P => jac.b[row][0],
                real::D_Y => jac.b[row][1],
                k => match STATES.iter().position(|&s| s == k) {
                    Some(j) => jac.a[row][j],
                    None => {
                        return Err(ModelError(format!(
                            "no partial derivative with respect to Real #{k} (not an input or a state)"
                        )));
                    }
                },
            })
        };
        for (slot, &unknown) in out.iter_mut().zip(unknowns) {
            let mut sum = 0.0;
            for (&known, &v) in knowns.iter().zip(seed) {
                sum += entry(unknown, known)? * v;
            }
            *slot = sum;
        }
        Ok(())
    }

    fn do_step(&mut self, _time: f64, step: f64) -> Result<(), ModelError> {
        let p = self.params();
        let u = self.effective_voltages();
        let x0 = self.state();
        let x = if self.linear() {
            // The exact solution of dynamics::linear_rhs.
            dynamics::linear_step(&p, &x0, u, step)
        } else {
            ode::integrate(|x| dynamics::rhs(&p, x, u, false), &x0, step, MAX_SUBSTEP)
        };
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            let name = ["pitch", "yaw", "pitch_rate", "yaw_rate"][i];
            return Err(ModelError(format!(
                "{name} became non-finite (inputs V_p = {}, V_y = {}); the state is unchanged",
                Number(u[0]),
                Number(u[1])
            )));
        }
        let r = &mut self.values.real;
        r[real::PITCH] = x[0];
        r[real::YAW] = x[1];
        r[real::PITCH_RATE] = x[2];
        r[real::YAW_RATE] = x[3];
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STATES: [usize; 4] = [real::PITCH, real::YAW, real::PITCH_RATE, real::YAW_RATE];
    const KNOWNS: [usize; 8] = [
        real::PITCH,
        real::YAW,
        real::PITCH_RATE,
        real::YAW_RATE,
        real::V_P,
        real::V_Y,
        real::D_P,
        real::D_Y,
    ];
    const UNKNOWNS: [usize; 6] = [
        real::PITCH,
        real::YAW,
        real::PITCH_RATE,
        real::YAW_RATE,
        real::PITCH_ACC,
        real::YAW_ACC,
    ];

    fn plant(linear: bool, saturation: bool, x: [f64; 4], v: [f64; 4]) -> Plant {
        let mut p = Plant::new();
        p.values.boolean[boolean::LINEAR] = linear;
        p.values.boolean[boolean::SATURATION] = saturation;
        for (i, k) in STATES.into_iter().enumerate() {
            p.values.real[k] = x[i];
        }
        for (i, k) in [real::V_P, real::V_Y, real::D_P, real::D_Y]
            .into_iter()
            .enumerate()
        {
            p.values.real[k] = v[i];
        }
        p.update_derivatives();
        p
    }

    /// x' as Model Exchange reads it: the states written, `update_derivatives`, then the
    /// derivative variables of the generated state table.
    fn me_derivatives(p: &Plant, x: &[f64; 4]) -> [f64; 4] {
        let mut q = p.clone();
        for (s, &v) in Plant::info().states.iter().zip(x) {
            q.values.real[s.state] = v;
        }
        q.update_derivatives();
        let mut d = [0.0; 4];
        for (slot, s) in d.iter_mut().zip(Plant::info().states) {
            *slot = q.values.real[s.derivative];
        }
        d
    }

    #[test]
    fn the_state_table_is_pitch_yaw_and_their_rates() {
        let states: Vec<(usize, usize)> = Plant::info()
            .states
            .iter()
            .map(|s| (s.state, s.derivative))
            .collect();
        assert_eq!(
            states,
            [
                (real::PITCH, real::PITCH_RATE),
                (real::YAW, real::YAW_RATE),
                (real::PITCH_RATE, real::PITCH_ACC),
                (real::YAW_RATE, real::YAW_ACC)
            ]
        );
    }

    #[test]
    fn the_cs_step_integrates_the_me_derivative_function() {
        let x0 = [0.2, -0.4, 0.7, -1.1];
        // Nonlinear: the step is RK4 of exactly the function Model Exchange exposes, bit for bit.
        for saturation in [false, true] {
            let mut p = plant(false, saturation, x0, [30.0, -3.0, 0.5, -0.25]);
            let reference = ode::integrate(|x| me_derivatives(&p, x), &x0, 0.05, MAX_SUBSTEP);
            p.do_step(0.0, 0.05).unwrap();
            assert_eq!(p.state(), reference);
        }
        // Linear: the exact step is the exact solution of that function (RK4 of it with 1e-4
        // substeps agrees to rounding).
        let mut p = plant(true, false, x0, [3.0, -2.0, 0.5, -0.25]);
        let reference = ode::integrate(|x| me_derivatives(&p, x), &x0, 0.5, 1e-4);
        p.do_step(0.0, 0.5).unwrap();
        for (a, b) in p.state().iter().zip(reference) {
            assert!((a - b).abs() < 1e-13, "{a} vs {b}");
        }
    }

    #[test]
    fn directional_derivatives_match_central_differences() {
        let points = [
            (false, false, [0.3, -0.2, 0.8, -1.3], [2.0, -1.0, 0.3, 0.1]),
            (false, true, [-0.6, 1.0, -0.4, 2.1], [30.0, 4.0, -0.2, 0.7]),
            (false, true, [0.1, 0.0, 0.2, -0.3], [-10.0, -20.0, 0.0, 0.0]),
            (true, false, [0.3, -0.2, 0.8, -1.3], [2.0, -1.0, 0.3, 0.1]),
        ];
        for (linear, saturation, x, v) in points {
            let p = plant(linear, saturation, x, v);
            let mut jac = [[0.0; 8]; 6];
            for (j, &known) in KNOWNS.iter().enumerate() {
                let mut column = [0.0; 6];
                p.directional_derivative(&UNKNOWNS, &[known], &[1.0], &mut column)
                    .unwrap();
                for i in 0..6 {
                    jac[i][j] = column[i];
                }
            }
            for (j, &known) in KNOWNS.iter().enumerate() {
                let h = 1e-5;
                let at = |delta: f64| {
                    let mut q = p.clone();
                    q.values.real[known] += delta;
                    q.update_derivatives();
                    UNKNOWNS.map(|u| q.values.real[u])
                };
                let (plus, minus) = (at(h), at(-h));
                for i in 0..6 {
                    let fd = (plus[i] - minus[i]) / (2.0 * h);
                    assert!(
                        (jac[i][j] - fd).abs() < 1e-7 * jac[i][j].abs().max(1.0),
                        "linear={linear} saturation={saturation}: d{}/d{} = {} vs {fd}",
                        UNKNOWNS[i],
                        known,
                        jac[i][j]
                    );
                }
            }
            // A seed combines columns linearly.
            let seed = [0.5, -1.0, 2.0, 0.25, 1.5, -0.5, 0.1, 3.0];
            let mut combined = [0.0; 6];
            p.directional_derivative(&UNKNOWNS, &KNOWNS, &seed, &mut combined)
                .unwrap();
            for i in 0..6 {
                let expected: f64 = (0..8).map(|j| jac[i][j] * seed[j]).sum();
                assert!((combined[i] - expected).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn at_rest_the_jacobian_is_the_linear_design_model() {
        let params = HeliParams::PAPER;
        let ff = params.gravity_feedforward(0.0);
        let m = linear_model::linear_design_model(&params);
        for linear in [false, true] {
            let p = plant(linear, true, [0.0; 4], [ff[0], ff[1], 0.0, 0.0]);
            for (i, &unknown) in [
                real::PITCH_RATE,
                real::YAW_RATE,
                real::PITCH_ACC,
                real::YAW_ACC,
            ]
            .iter()
            .enumerate()
            {
                for (j, &known) in KNOWNS.iter().enumerate() {
                    let mut d = [0.0];
                    p.directional_derivative(&[unknown], &[known], &[1.0], &mut d)
                        .unwrap();
                    let expected = if j < 4 { m.a[(i, j)] } else { m.b[(i, j % 2)] };
                    assert!(
                        (d[0] - expected).abs() < 1e-9,
                        "linear={linear}: ({i}, {j}) {} vs {expected}",
                        d[0]
                    );
                }
            }
        }
    }

    #[test]
    fn unknown_partials_are_refused() {
        let p = plant(false, false, [0.0; 4], [0.0; 4]);
        let mut d = [0.0];
        assert!(
            p.directional_derivative(&[real::K_PP], &[real::V_P], &[1.0], &mut d)
                .is_err()
        );
        assert!(
            p.directional_derivative(&[real::PITCH_ACC], &[real::K_PP], &[1.0], &mut d)
                .is_err()
        );
    }
}
