//! The unit costs of a packaged FMU through the C ABI (the `fmi` crate's importer), as a host
//! calls them, for the benchmark (`benches/fmu_steps.rs`, group `me_derivatives_vs_cs_step`)
//! and the instruction count (`examples/fmi_call_cost.rs` under callgrind):
//!
//! - one Model Exchange derivative evaluation, what an ODE solver calls per stage:
//!   `fmi2SetTime` + `fmi2SetContinuousStates` (all states) + `fmi2SetReal` (the FMU's inputs)
//!   + `fmi2GetDerivatives` (all derivatives), in Continuous-Time Mode;
//! - one Co-Simulation step, what a master calls per communication step: `fmi2SetReal` (the
//!   inputs) + `fmi2DoStep` (h = 1 ms) + `fmi2GetReal` (the outputs the loop reads).
//!
//! Both alternate between two input vectors (and the evaluation between two state vectors),
//! so that no call repeats the previous one's arguments; the motion stays bounded.

use std::path::Path;

use anyhow::{Result, anyhow};
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS, InstanceME, ModelExchange};
use heli_models::cases::{StartValue, StartValues};
use heli_models::experiment::{CONTROLLER_OUTPUTS, MEASUREMENTS, PLANT_INPUTS, REFERENCES};

use crate::fmus::Fmu;

/// The communication step of the Co-Simulation step, s.
pub const H: f64 = 1e-3;

/// What one FMU gets: start values, inputs (two alternating vectors) and the outputs read.
pub struct Workload {
    pub start: StartValues,
    pub inputs: Vec<&'static str>,
    pub values: [Vec<f64>; 2],
    pub outputs: Vec<&'static str>,
}

/// The plant: the gravity feed-forward of the paper's parameters at pitch 0, -+0.5 V on each
/// motor; the four measurements read.
pub fn plant_workload() -> Workload {
    let ff = heli_models::params::HeliParams::PAPER.gravity_feedforward(0.0);
    Workload {
        start: StartValues::new(),
        inputs: PLANT_INPUTS.to_vec(),
        values: [
            vec![ff[0] + 0.5, ff[1] + 0.5, 0.0, 0.0],
            vec![ff[0] - 0.5, ff[1] - 0.5, 0.0, 0.0],
        ],
        outputs: MEASUREMENTS.to_vec(),
    }
}

/// The controller in `pi_sfb_pio` with the gravity feed-forward: measurements near the
/// references of the step case; the four voltages read (V_p, V_y, u_p, u_y).
pub fn controller_workload() -> Workload {
    Workload {
        start: [
            ("mode".to_string(), StartValue::Item("pi_sfb_pio".into())),
            ("gravity_ff".to_string(), StartValue::Boolean(true)),
        ]
        .into_iter()
        .collect(),
        inputs: MEASUREMENTS.iter().chain(&REFERENCES).copied().collect(),
        values: [
            vec![0.5, 0.5, 0.1, 0.1, 1.0, 1.0],
            vec![0.6, 0.4, -0.1, 0.1, 1.0, 1.0],
        ],
        outputs: CONTROLLER_OUTPUTS.to_vec(),
    }
}

fn fmi_error(what: &str, e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("{what} failed: {e}")
}

fn initialize(instance: &mut impl Common, fmu: &Fmu, start: &StartValues) -> Result<()> {
    let v = fmu.typed(start)?;
    Common::setup_experiment(instance, None, 0.0, None)
        .map_err(|e| fmi_error("fmi2SetupExperiment", e))?;
    Common::set_boolean(instance, &v.boolean.0, &v.boolean.1)
        .map_err(|e| fmi_error("fmi2SetBoolean", e))?;
    Common::set_integer(instance, &v.integer.0, &v.integer.1)
        .map_err(|e| fmi_error("fmi2SetInteger", e))?;
    Common::set_real(instance, &v.real.0, &v.real.1).map_err(|e| fmi_error("fmi2SetReal", e))?;
    Common::enter_initialization_mode(instance)
        .map_err(|e| fmi_error("fmi2EnterInitializationMode", e))?;
    Common::exit_initialization_mode(instance)
        .map_err(|e| fmi_error("fmi2ExitInitializationMode", e))?;
    Ok(())
}

/// A Model Exchange instance in Continuous-Time Mode and the arguments of its evaluations.
pub struct MeEvaluation {
    // The instance is freed before its FMU's unzipped directory is deleted.
    instance: InstanceME,
    _fmu: Fmu,
    inputs: Vec<u32>,
    values: [Vec<f64>; 2],
    states: [Vec<f64>; 2],
    derivatives: Vec<f64>,
    time: f64,
    k: usize,
}

impl MeEvaluation {
    pub fn new(path: &Path, w: &Workload) -> Result<MeEvaluation> {
        let fmu = Fmu::load(path)?;
        let n = fmu.description.states.len();
        let mut instance = fmu
            .import
            .instantiate_me("call_cost_me", false, false)
            .map_err(|e| fmi_error("fmi2Instantiate (Model Exchange)", e))?;
        initialize(&mut instance, &fmu, &w.start)?;
        let mut flags = fmi::EventFlags::default();
        ModelExchange::new_discrete_states(&mut instance, &mut flags)
            .map_err(|e| fmi_error("fmi2NewDiscreteStates", e))?;
        ModelExchange::enter_continuous_time_mode(&mut instance)
            .map_err(|e| fmi_error("fmi2EnterContinuousTimeMode", e))?;
        let mut x = vec![0.0; n];
        ModelExchange::get_continuous_states(&mut instance, &mut x)
            .map_err(|e| fmi_error("fmi2GetContinuousStates", e))?;
        let shifted = x.iter().enumerate().map(|(i, v)| v + 0.01 * (i + 1) as f64);
        let states = [shifted.collect(), x];
        let inputs = w.inputs.iter().map(|n| fmu.vr(n)).collect::<Result<_>>()?;
        Ok(MeEvaluation {
            instance,
            _fmu: fmu,
            inputs,
            values: w.values.clone(),
            states,
            derivatives: vec![0.0; n],
            time: 0.0,
            k: 0,
        })
    }

    /// One evaluation: fmi2SetTime + fmi2SetContinuousStates + fmi2SetReal + fmi2GetDerivatives;
    /// returns the first derivative.
    pub fn evaluate(&mut self) -> f64 {
        let i = self.k % 2;
        self.k += 1;
        self.time += H;
        let inst = &mut self.instance;
        ModelExchange::set_time(inst, self.time).expect("fmi2SetTime");
        ModelExchange::set_continuous_states(inst, &self.states[i])
            .expect("fmi2SetContinuousStates");
        Common::set_real(inst, &self.inputs, &self.values[i]).expect("fmi2SetReal");
        ModelExchange::get_derivatives(inst, &mut self.derivatives).expect("fmi2GetDerivatives");
        self.derivatives[0]
    }
}

/// An initialized Co-Simulation instance and the arguments of its steps.
pub struct CsStep {
    instance: InstanceCS,
    fmu: Fmu,
    start: StartValues,
    inputs: Vec<u32>,
    values: [Vec<f64>; 2],
    outputs: Vec<u32>,
    read: Vec<f64>,
    time: f64,
    k: usize,
}

impl CsStep {
    pub fn new(path: &Path, w: &Workload) -> Result<CsStep> {
        let fmu = Fmu::load(path)?;
        let mut instance = fmu
            .import
            .instantiate_cs("call_cost_cs", false, false)
            .map_err(|e| fmi_error("fmi2Instantiate (Co-Simulation)", e))?;
        initialize(&mut instance, &fmu, &w.start)?;
        let inputs = w.inputs.iter().map(|n| fmu.vr(n)).collect::<Result<_>>()?;
        let outputs: Vec<u32> = w.outputs.iter().map(|n| fmu.vr(n)).collect::<Result<_>>()?;
        Ok(CsStep {
            read: vec![0.0; outputs.len()],
            instance,
            fmu,
            start: w.start.clone(),
            inputs,
            values: w.values.clone(),
            outputs,
            time: 0.0,
            k: 0,
        })
    }

    /// Back to t = 0 (fmi2Terminate, fmi2Reset and initialization), not part of a step.
    pub fn restart(&mut self) -> Result<()> {
        Common::terminate(&mut self.instance).map_err(|e| fmi_error("fmi2Terminate", e))?;
        Common::reset(&mut self.instance).map_err(|e| fmi_error("fmi2Reset", e))?;
        initialize(&mut self.instance, &self.fmu, &self.start)?;
        self.time = 0.0;
        Ok(())
    }

    /// One step: fmi2SetReal + fmi2DoStep(h = 1 ms) + fmi2GetReal; returns the first output.
    pub fn step(&mut self) -> f64 {
        let i = self.k % 2;
        self.k += 1;
        let inst = &mut self.instance;
        Common::set_real(inst, &self.inputs, &self.values[i]).expect("fmi2SetReal");
        inst.do_step(self.time, H, true).expect("fmi2DoStep");
        self.time += H;
        Common::get_real(inst, &self.outputs, &mut self.read).expect("fmi2GetReal");
        self.read[0]
    }
}
