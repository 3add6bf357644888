//! One closed-loop run of the plant and the controller ([`Experiment`]) and the co-simulation
//! scheme that runs it ([`run`]), for any pair of units: the models in process ([`InProcess`],
//! what the design tools evaluate), or the two FMUs through an importer (the sweep's master).
//! One scheme, so a design evaluated in process is exactly what the FMUs then do.
//!
//! The scheme is Gauss-Seidel with zero-order hold, the same as the project's fmpy driver
//! (`python/heli_cosim/cosim.py`). At each communication point t_k = k h (the last one t_stop):
//!
//! 1. read the plant outputs y_k = [pitch, yaw, pitch_rate, yaw_rate] (no direct feed-through);
//! 2. set the controller inputs: the measurements y_k and the reference r(t_k);
//! 3. read the controller outputs [V_p, V_y, u_p, u_y] (direct feed-through from y_k);
//! 4. set the plant inputs V_p, V_y and the disturbance d(t_k);
//! 5. hand the sample to the observer, then step both units from t_k over t_{k+1} - t_k.
//!
//! Sample k belongs to t_k; the inputs of a sample are held over the step that starts there.

use fmu_model::{Model, ModelError, VarKind};

use crate::cases::{self, Case, Disturbance, StartValue, StartValues};
use crate::controller::Controller;
use crate::generated::{heli_controller as ctrl, heli_plant as plant_table};
use crate::params::{HeliParams, UNCERTAIN};
use crate::plant::Plant;

/// The plant outputs the controller measures, in the order of a sample's `y`.
pub const MEASUREMENTS: [&str; 4] = ["pitch", "yaw", "pitch_rate", "yaw_rate"];
/// The controller's reference inputs, in the order of `r`.
pub const REFERENCES: [&str; 2] = ["pitch_ref", "yaw_ref"];
/// The controller outputs read at each point, in the order of `[v, u]`.
pub const CONTROLLER_OUTPUTS: [&str; 4] = ["V_p", "V_y", "u_p", "u_y"];
/// The plant's inputs, in the order of `[v, d]`.
pub const PLANT_INPUTS: [&str; 4] = ["V_p", "V_y", "d_p", "d_y"];

/// Everything one closed-loop run needs besides the two units.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// Step reference [pitch, yaw] (rad) from t = 0.
    pub reference: [f64; 2],
    pub disturbance: Option<Disturbance>,
    /// Start values of the plant besides its physical parameters.
    pub plant_start: StartValues,
    /// The plant's ten physical parameters (in the order of [`HeliParams::NAMES`]); the
    /// controller keeps its own nominal model.
    pub parameters: [f64; UNCERTAIN],
    pub controller_start: StartValues,
    pub t_stop: f64,
    pub step: f64,
}

impl Experiment {
    /// `case` on the plant model `plant` with `controller`, the plant's physical parameters
    /// `nominal` scaled by the case (t_stop and the step of `experiments/cases.toml`).
    pub fn new(
        case: &Case,
        plant: &cases::Plant,
        controller: &cases::Controller,
        nominal: [f64; UNCERTAIN],
    ) -> Experiment {
        let mut plant_start = plant.plant_start.clone();
        plant_start.extend(case.plant_start.clone());
        let mut controller_start = plant.controller_start.clone();
        controller_start.extend(controller.start_values());
        controller_start.extend(case.controller_start.clone());
        let e = cases::experiments();
        Experiment {
            reference: case.reference,
            disturbance: case.disturbance,
            plant_start,
            parameters: nominal.map(|p| p * case.parameter_scale),
            controller_start,
            t_stop: e.t_stop,
            step: e.step,
        }
    }

    /// The case, plant and controller named `case`, `plant` and `controller` in
    /// `experiments/cases.toml`, with the plant's default parameters (its model description's).
    pub fn named(case: &str, plant: &str, controller: &str) -> Result<Experiment, String> {
        let e = cases::experiments();
        Ok(Experiment::new(
            e.case(case)?,
            e.plant(plant)?,
            e.controller(controller)?,
            HeliParams::PAPER.uncertain(),
        ))
    }

    /// The plant's start values, its physical parameters included.
    pub fn plant_start_values(&self) -> StartValues {
        let mut start = self.plant_start.clone();
        for (name, value) in HeliParams::NAMES.iter().zip(self.parameters) {
            start.insert(name.to_string(), StartValue::Real(value));
        }
        start
    }

    /// d(t).
    pub fn disturbance_at(&self, t: f64) -> [f64; 2] {
        self.disturbance.map_or([0.0, 0.0], |d| d.at(t))
    }

    /// The window [onset, t_stop] of the disturbance-rejection metrics, if there is one.
    pub fn window(&self) -> Option<(f64, f64)> {
        self.disturbance.map(|d| (d.onset, self.t_stop))
    }
}

/// A communication grid that cannot be: a step size or stop time that is not positive.
#[derive(Debug, Clone, PartialEq)]
pub struct GridError {
    pub t_stop: f64,
    pub step: f64,
}

impl std::fmt::Display for GridError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the step size and the stop time must be positive (h = {}, t_stop = {})",
            self.step, self.t_stop
        )
    }
}

impl std::error::Error for GridError {}

impl From<GridError> for ModelError {
    fn from(e: GridError) -> Self {
        ModelError(e.to_string())
    }
}

/// `[0, h, 2h, ...]` up to `t_stop` included, the last interval shortened if h does not divide
/// t_stop: point k is `k * h` in floating point, exactly as the fmpy driver computes it, so that
/// every master hands the FMUs bit-identical times and step sizes.
pub fn communication_points(t_stop: f64, h: f64) -> Result<Vec<f64>, GridError> {
    if !(h > 0.0 && t_stop > 0.0 && (t_stop / h).is_finite()) {
        return Err(GridError { t_stop, step: h });
    }
    let n = (t_stop / h + 1e-9).floor() as usize;
    let mut points: Vec<f64> = (0..=n).map(|k| k as f64 * h).collect();
    let last = points[n];
    if t_stop - last > 1e-9 * h {
        points.push(t_stop);
    } else {
        points[n] = t_stop;
    }
    Ok(points)
}

/// A response has diverged once |pitch| or |yaw| exceeds this (rad), or an angle is not
/// finite: far outside anything a stable loop does after a 1 rad step (the models would go on
/// integrating a diverging state, so a run is stopped there). The sweep and the robust design
/// both stop their runs by it.
pub const DIVERGENCE_BOUND: f64 = 10.0;

/// One communication point as the scheme saw it: the values held over the step from `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    /// Plant outputs [pitch, yaw, pitch_rate, yaw_rate].
    pub y: [f64; 4],
    /// Controller outputs V = [V_p, V_y] (motor voltages, feed-forward included).
    pub v: [f64; 2],
    /// Controller outputs u = [u_p, u_y] (without the feed-forward).
    pub u: [f64; 2],
    /// Reference r(t) and disturbance d(t).
    pub r: [f64; 2],
    pub d: [f64; 2],
}

impl Sample {
    /// Are both angles finite and within [`DIVERGENCE_BOUND`]?
    pub fn angles_bounded(&self) -> bool {
        self.y[..2]
            .iter()
            .all(|a| a.is_finite() && a.abs() < DIVERGENCE_BOUND)
    }
}

/// What the observer wants after a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    /// End the run here (e.g. the response has diverged).
    Stop,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// Every communication point up to t_stop was reached.
    Completed,
    /// The observer asked to stop at this time.
    Stopped { t: f64 },
    /// A unit's step failed at this time (for example a state became non-finite).
    StepFailed { t: f64, unit: Unit },
}

/// The two units of the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    Plant,
    Controller,
}

impl Unit {
    /// The model identifier of the unit's FMU.
    pub fn model_identifier(self) -> &'static str {
        match self {
            Unit::Plant => plant_table::MODEL_IDENTIFIER,
            Unit::Controller => ctrl::MODEL_IDENTIFIER,
        }
    }
}

/// A plant and a controller the scheme can drive.
pub trait LoopUnits {
    type Error;
    /// Both units back to their instantiated state if they ran before, the experiment's start
    /// values applied, initialized at t = 0 for a run to `exp.t_stop`.
    fn initialize(&mut self, exp: &Experiment) -> Result<(), Self::Error>;
    /// [pitch, yaw, pitch_rate, yaw_rate].
    fn plant_outputs(&mut self) -> Result<[f64; 4], Self::Error>;
    fn set_controller_inputs(&mut self, y: &[f64; 4], r: [f64; 2]) -> Result<(), Self::Error>;
    /// [V_p, V_y, u_p, u_y].
    fn controller_outputs(&mut self) -> Result<[f64; 4], Self::Error>;
    fn set_plant_inputs(&mut self, v: [f64; 2], d: [f64; 2]) -> Result<(), Self::Error>;
    /// One step of `unit` from `t` over `h`; false if it failed (the run then ends with
    /// [`Outcome::StepFailed`]: that is a result, not an error of the scheme).
    fn step(&mut self, unit: Unit, t: f64, h: f64) -> bool;
    fn terminate(&mut self) -> Result<(), Self::Error>;
}

/// Runs `exp` on `units` with the scheme of the module documentation, handing every sample to
/// `observer`.
pub fn run<U: LoopUnits>(
    units: &mut U,
    exp: &Experiment,
    mut observer: impl FnMut(&Sample) -> Flow,
) -> Result<Outcome, U::Error>
where
    U::Error: From<GridError>,
{
    let times = communication_points(exp.t_stop, exp.step)?;
    units.initialize(exp)?;
    for (k, &t) in times.iter().enumerate() {
        let r = exp.reference;
        let d = exp.disturbance_at(t);
        let y = units.plant_outputs()?;
        units.set_controller_inputs(&y, r)?;
        let out = units.controller_outputs()?;
        units.set_plant_inputs([out[0], out[1]], d)?;
        let sample = Sample {
            t,
            y,
            v: [out[0], out[1]],
            u: [out[2], out[3]],
            r,
            d,
        };
        if observer(&sample) == Flow::Stop {
            units.terminate()?;
            return Ok(Outcome::Stopped { t });
        }
        let Some(&t_next) = times.get(k + 1) else {
            break;
        };
        let h = t_next - t;
        for unit in [Unit::Plant, Unit::Controller] {
            if !units.step(unit, t, h) {
                return Ok(Outcome::StepFailed { t, unit });
            }
        }
    }
    units.terminate()?;
    Ok(Outcome::Completed)
}

/// Runs `exp` on `units` and records every sample.
pub fn record<U: LoopUnits>(units: &mut U, exp: &Experiment) -> Result<(Outcome, Record), U::Error>
where
    U::Error: From<GridError>,
{
    let mut rec = Record::default();
    let outcome = run(units, exp, |s| {
        rec.push(s);
        Flow::Continue
    })?;
    Ok((outcome, rec))
}

/// The signals the metrics need, one entry per sample; reused from run to run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Record {
    pub t: Vec<f64>,
    pub pitch: Vec<f64>,
    pub yaw: Vec<f64>,
    pub v_p: Vec<f64>,
    pub v_y: Vec<f64>,
}

impl Record {
    pub fn clear(&mut self) {
        for v in [
            &mut self.t,
            &mut self.pitch,
            &mut self.yaw,
            &mut self.v_p,
            &mut self.v_y,
        ] {
            v.clear();
        }
    }

    pub fn push(&mut self, s: &Sample) {
        self.t.push(s.t);
        self.pitch.push(s.y[0]);
        self.yaw.push(s.y[1]);
        self.v_p.push(s.v[0]);
        self.v_y.push(s.v[1]);
    }
}

/// Writes `start` into a model's values, by variable name.
fn apply_start<M: Model>(model: &mut M, start: &StartValues) -> Result<(), ModelError> {
    let info = M::info();
    for (name, value) in start {
        let v = info.variable_by_name(name).ok_or_else(|| {
            ModelError(format!("{} has no variable {name}", info.model_identifier))
        })?;
        let values = model.values_mut();
        match (v.kind, value) {
            (VarKind::Real, StartValue::Real(x)) => values.real[v.index] = *x,
            (VarKind::Boolean, StartValue::Boolean(b)) => values.boolean[v.index] = *b,
            (VarKind::Enumeration, StartValue::Item(item)) => {
                values.integer[v.index] = v
                    .item_value(item)
                    .ok_or_else(|| ModelError(format!("{item:?} is not an item of {name}")))?;
            }
            _ => {
                return Err(ModelError(format!(
                    "{name} is a {}, not {value:?}",
                    v.kind.as_str()
                )));
            }
        }
    }
    Ok(())
}

/// The plant and controller models in process, without the FMI layer (the design tools'
/// evaluations).
#[derive(Debug, Clone)]
pub struct InProcess {
    pub plant: Plant,
    pub controller: Controller,
}

impl Default for InProcess {
    fn default() -> Self {
        InProcess {
            plant: Plant::new(),
            controller: Controller::new(),
        }
    }
}

impl LoopUnits for InProcess {
    type Error = ModelError;

    fn initialize(&mut self, exp: &Experiment) -> Result<(), ModelError> {
        *self = InProcess::default();
        apply_start(&mut self.plant, &exp.plant_start_values())?;
        apply_start(&mut self.controller, &exp.controller_start)?;
        self.plant.validate()?;
        self.controller.validate()?;
        self.plant.reset_states();
        self.controller.reset_states();
        Ok(())
    }

    fn plant_outputs(&mut self) -> Result<[f64; 4], ModelError> {
        Ok(self.plant.state())
    }

    fn set_controller_inputs(&mut self, y: &[f64; 4], r: [f64; 2]) -> Result<(), ModelError> {
        use ctrl::real;
        let inputs = [real::PITCH, real::YAW, real::PITCH_RATE, real::YAW_RATE]
            .into_iter()
            .zip(*y)
            .chain([(real::PITCH_REF, r[0]), (real::YAW_REF, r[1])]);
        for (index, value) in inputs {
            self.controller.write_input_or_state(index, value);
        }
        Ok(())
    }

    fn controller_outputs(&mut self) -> Result<[f64; 4], ModelError> {
        use ctrl::real;
        self.controller.update_outputs();
        let r = self.controller.values().real;
        Ok([r[real::V_P], r[real::V_Y], r[real::U_P], r[real::U_Y]])
    }

    fn set_plant_inputs(&mut self, v: [f64; 2], d: [f64; 2]) -> Result<(), ModelError> {
        use plant_table::real;
        for (index, value) in [
            (real::V_P, v[0]),
            (real::V_Y, v[1]),
            (real::D_P, d[0]),
            (real::D_Y, d[1]),
        ] {
            self.plant.write_input_or_state(index, value);
        }
        Ok(())
    }

    fn step(&mut self, unit: Unit, t: f64, h: f64) -> bool {
        match unit {
            Unit::Plant => self.plant.do_step(t, h).is_ok(),
            Unit::Controller => self.controller.do_step(t, h).is_ok(),
        }
    }

    fn terminate(&mut self) -> Result<(), ModelError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::gains::default_k_lqr;
    use crate::plant::linear_model::linear_design_model;

    #[test]
    fn communication_points_cover_the_run() {
        let p = communication_points(10.0, 1e-3).unwrap();
        assert_eq!(p.len(), 10_001);
        assert_eq!(p[0], 0.0);
        assert_eq!(p[10_000], 10.0);
        assert_eq!(p[1234], 1234.0 * 1e-3);
        // 0.25 s in steps of 0.1 s: 0, 0.1, 0.2 and a shortened last step to 0.25.
        let q = communication_points(0.25, 0.1).unwrap();
        assert_eq!(q.len(), 4);
        assert_eq!(q[3], 0.25);
        assert!(communication_points(1.0, 0.0).is_err());
    }

    /// The linear plant under the LQR law has the closed form of the exact discrete loop
    /// x_k+1 = Phi x_k + Gamma u_k with u_k = -K (x_k - [r; 0]) (zero-order hold, exact plant
    /// step): checked against that recursion built here from expm of the linear model.
    #[test]
    fn linear_lqr_loop_matches_the_zero_order_hold_recursion() {
        let mut exp = Experiment::named("nominal", "linear", "lqr").unwrap();
        exp.reference = [0.5, 1.0];
        exp.t_stop = 2.0;
        exp.step = 1e-2;
        let (outcome, rec) = record(&mut InProcess::default(), &exp).unwrap();
        assert_eq!(outcome, Outcome::Completed);
        let model = linear_design_model(&HeliParams::PAPER);
        let mut aug = nalgebra::SMatrix::<f64, 6, 6>::zeros();
        aug.fixed_view_mut::<4, 4>(0, 0)
            .copy_from(&(model.a * exp.step));
        aug.fixed_view_mut::<4, 2>(0, 4)
            .copy_from(&(model.b * exp.step));
        let m = aug.exp();
        let (phi, gamma) = (m.fixed_view::<4, 4>(0, 0), m.fixed_view::<4, 2>(0, 4));
        let k = default_k_lqr();
        let target = nalgebra::Vector4::new(0.5, 1.0, 0.0, 0.0);
        let mut x = nalgebra::Vector4::<f64>::zeros();
        for i in 0..rec.t.len() {
            assert!((rec.pitch[i] - x[0]).abs() < 1e-9, "step {i}");
            assert!((rec.yaw[i] - x[1]).abs() < 1e-9, "step {i}");
            let u = -(k * (x - target));
            assert!((rec.v_p[i] - u[0]).abs() < 1e-9 && (rec.v_y[i] - u[1]).abs() < 1e-9);
            x = phi * x + gamma * u;
        }
    }

    #[test]
    fn the_saturated_hardware_step_stays_within_the_limits() {
        let exp = Experiment::named("hardware_step_saturated", "nonlinear", "pi_sfb_pio").unwrap();
        let (_, rec) = record(&mut InProcess::default(), &exp).unwrap();
        assert_eq!(rec.t.len(), 10_001);
        assert!(rec.v_p.iter().all(|v| v.abs() <= 24.0));
        assert!(rec.v_y.iter().all(|v| v.abs() <= 15.0));
        let last = rec.t.len() - 1;
        assert!((rec.pitch[last] - 0.5).abs() < 1e-2 && (rec.yaw[last] - 1.0).abs() < 1e-2);
    }

    #[test]
    fn unknown_start_values_are_errors() {
        let mut exp = Experiment::named("nominal", "nonlinear", "lqr").unwrap();
        assert!(Experiment::named("nominal", "nonlinear", "pid").is_err());
        exp.controller_start
            .insert("K9[1,1]".into(), StartValue::Real(1.0));
        assert!(run(&mut InProcess::default(), &exp, |_| Flow::Continue).is_err());
        exp.controller_start
            .insert("mode".into(), StartValue::Item("pid".into()));
        exp.controller_start.remove("K9[1,1]");
        assert!(run(&mut InProcess::default(), &exp, |_| Flow::Continue).is_err());
    }
}
