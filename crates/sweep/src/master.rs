//! The co-simulation master of heli_plant.fmu + heli_controller.fmu through the `fmi` crate's
//! importer: the project's one scheme (`heli_models::experiment::run`, the same as the fmpy
//! driver's Gauss-Seidel scheme) on a pair of FMU instances.
//!
//! The instances are made once and reused: every run after the first starts with fmi2Reset
//! (instantiation unzips nothing, but it allocates and validates; reset only re-initializes).
//! An importer's instances are not `Send`: each worker thread owns its own [`Master`].
//! Within a run, the inputs that keep their value (the references, the disturbances) are set
//! only when they change (`Sent`).

use anyhow::{Context, Result, anyhow};
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use heli_models::experiment::{
    self, CONTROLLER_OUTPUTS, Experiment, Flow, LoopUnits, MEASUREMENTS, Outcome, PLANT_INPUTS,
    REFERENCES, Sample, Unit,
};
use heli_models::params::UNCERTAIN;

use crate::fmus::{self, Fmu, FmuPaths, TypedValues};

/// Value references of every variable the scheme exchanges, read from the model descriptions.
/// Each list of inputs ends with the ones that are usually constant over a run (the
/// references, the disturbances): [`Sent`] leaves those out while they keep their value.
struct References {
    plant_outputs: [u32; 4],
    /// V_p, V_y, then d_p, d_y.
    plant_inputs: [u32; 4],
    /// The four measurements, then pitch_ref, yaw_ref.
    controller_inputs: [u32; 6],
    controller_outputs: [u32; 4],
}

impl References {
    fn read(plant: &Fmu, controller: &Fmu) -> Result<References> {
        let [p, y, pr, yr] = MEASUREMENTS;
        let [pitch_ref, yaw_ref] = REFERENCES;
        Ok(References {
            plant_outputs: plant.vrs(MEASUREMENTS)?,
            plant_inputs: plant.vrs(PLANT_INPUTS)?,
            controller_inputs: controller.vrs([p, y, pr, yr, pitch_ref, yaw_ref])?,
            controller_outputs: controller.vrs(CONTROLLER_OUTPUTS)?,
        })
    }
}

/// The last references and disturbances set in this run (their bits), or None before the
/// first set. An FMU keeps an input's value until the importer sets it again, so a set that
/// would repeat them leaves them out: 6 values a step instead of 10 while they do not change
/// (the disturbance case changes d once). A failed set ends the run, and every run starts
/// with a fresh `Sent` (`initialize`), so a value recorded but refused is never relied on.
#[derive(Debug, Default)]
struct Sent {
    reference: Option<[u64; 2]>,
    disturbance: Option<[u64; 2]>,
}

/// Is `value` what was `sent` last? Records it as sent if not (the caller then sets it).
fn already_sent(sent: &mut Option<[u64; 2]>, value: [f64; 2]) -> bool {
    let bits = value.map(f64::to_bits);
    if *sent == Some(bits) {
        return true;
    }
    *sent = Some(bits);
    false
}

/// A plant instance and a controller instance.
pub struct Master {
    // Field order matters: the instances are freed before their importers delete the
    // unzipped directories.
    plant: InstanceCS,
    controller: InstanceCS,
    refs: References,
    sent: Sent,
    nominal: [f64; UNCERTAIN],
    used: bool,
    plant_fmu: Fmu,
    controller_fmu: Fmu,
}

fn fmi_error(what: &str, e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("{what} failed: {e}")
}

/// Sets `values` on `instance`, one call per type; `who` names the FMU in messages.
fn set_all(instance: &mut InstanceCS, values: &TypedValues, who: &str) -> Result<()> {
    let (vr, v) = &values.boolean;
    Common::set_boolean(instance, vr, v)
        .map_err(|e| fmi_error(&format!("{who} fmi2SetBoolean"), e))?;
    let (vr, v) = &values.integer;
    Common::set_integer(instance, vr, v)
        .map_err(|e| fmi_error(&format!("{who} fmi2SetInteger"), e))?;
    let (vr, v) = &values.real;
    Common::set_real(instance, vr, v).map_err(|e| fmi_error(&format!("{who} fmi2SetReal"), e))?;
    Ok(())
}

fn initialize(
    instance: &mut InstanceCS,
    values: &TypedValues,
    t_stop: f64,
    who: &str,
) -> Result<()> {
    Common::setup_experiment(instance, None, 0.0, Some(t_stop))
        .map_err(|e| fmi_error(&format!("{who} fmi2SetupExperiment"), e))?;
    set_all(instance, values, who)?;
    Common::enter_initialization_mode(instance)
        .map_err(|e| fmi_error(&format!("{who} fmi2EnterInitializationMode"), e))?;
    Common::exit_initialization_mode(instance)
        .map_err(|e| fmi_error(&format!("{who} fmi2ExitInitializationMode"), e))?;
    Ok(())
}

impl Master {
    /// Imports both FMUs (a private unzipped copy for this master) and instantiates each once.
    pub fn new(paths: &FmuPaths, name: &str) -> Result<Master> {
        let plant_fmu = Fmu::load(&paths.plant)?;
        let controller_fmu = Fmu::load(&paths.controller)?;
        let refs = References::read(&plant_fmu, &controller_fmu)?;
        let nominal = fmus::nominal_of(&plant_fmu.description)?;
        let plant = plant_fmu
            .import
            .instantiate_cs(&format!("{name}.plant"), false, false)
            .map_err(|e| fmi_error("fmi2Instantiate of heli_plant", e))?;
        let controller = controller_fmu
            .import
            .instantiate_cs(&format!("{name}.controller"), false, false)
            .map_err(|e| fmi_error("fmi2Instantiate of heli_controller", e))?;
        Ok(Master {
            plant,
            controller,
            refs,
            sent: Sent::default(),
            nominal,
            used: false,
            plant_fmu,
            controller_fmu,
        })
    }

    /// The plant's default physical parameters (the start values in its model description).
    pub fn nominal_parameters(&self) -> [f64; UNCERTAIN] {
        self.nominal
    }

    /// Runs one closed loop, handing every communication point to `observer`.
    pub fn run(
        &mut self,
        exp: &Experiment,
        observer: impl FnMut(&Sample) -> Flow,
    ) -> Result<Outcome> {
        experiment::run(self, exp, observer)
    }
}

impl LoopUnits for Master {
    type Error = anyhow::Error;

    fn initialize(&mut self, exp: &Experiment) -> Result<()> {
        if self.used {
            Common::reset(&mut self.plant).map_err(|e| fmi_error("fmi2Reset of the plant", e))?;
            Common::reset(&mut self.controller)
                .map_err(|e| fmi_error("fmi2Reset of the controller", e))?;
        }
        self.used = true;
        // Reset or not, the next sets send every input.
        self.sent = Sent::default();
        let plant = self.plant_fmu.typed(&exp.plant_start_values())?;
        let controller = self.controller_fmu.typed(&exp.controller_start)?;
        initialize(&mut self.plant, &plant, exp.t_stop, "plant")
            .context("initializing the plant")?;
        initialize(&mut self.controller, &controller, exp.t_stop, "controller")
            .context("initializing the controller")?;
        Ok(())
    }

    fn plant_outputs(&mut self) -> Result<[f64; 4]> {
        let mut y = [0.0; 4];
        Common::get_real(&mut self.plant, &self.refs.plant_outputs, &mut y)
            .map_err(|e| fmi_error("plant fmi2GetReal", e))?;
        Ok(y)
    }

    fn set_controller_inputs(&mut self, y: &[f64; 4], r: [f64; 2]) -> Result<()> {
        let values = [y[0], y[1], y[2], y[3], r[0], r[1]];
        let n = if already_sent(&mut self.sent.reference, r) {
            4
        } else {
            6
        };
        Common::set_real(
            &mut self.controller,
            &self.refs.controller_inputs[..n],
            &values[..n],
        )
        .map_err(|e| fmi_error("controller fmi2SetReal", e))?;
        Ok(())
    }

    fn controller_outputs(&mut self) -> Result<[f64; 4]> {
        let mut out = [0.0; 4];
        Common::get_real(
            &mut self.controller,
            &self.refs.controller_outputs,
            &mut out,
        )
        .map_err(|e| fmi_error("controller fmi2GetReal", e))?;
        Ok(out)
    }

    fn set_plant_inputs(&mut self, v: [f64; 2], d: [f64; 2]) -> Result<()> {
        let values = [v[0], v[1], d[0], d[1]];
        let n = if already_sent(&mut self.sent.disturbance, d) {
            2
        } else {
            4
        };
        Common::set_real(&mut self.plant, &self.refs.plant_inputs[..n], &values[..n])
            .map_err(|e| fmi_error("plant fmi2SetReal", e))?;
        Ok(())
    }

    fn step(&mut self, unit: Unit, t: f64, h: f64) -> bool {
        let instance = match unit {
            Unit::Plant => &mut self.plant,
            Unit::Controller => &mut self.controller,
        };
        instance.do_step(t, h, true).is_ok()
    }

    fn terminate(&mut self) -> Result<()> {
        Common::terminate(&mut self.plant).map_err(|e| fmi_error("plant fmi2Terminate", e))?;
        Common::terminate(&mut self.controller)
            .map_err(|e| fmi_error("controller fmi2Terminate", e))?;
        Ok(())
    }
}
