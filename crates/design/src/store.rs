//! Storing a design where the tools read it:
//!
//! - [`write_gains`]: tuned PI-SFB + PIO gains as the start values of the controller's model
//!   description (`modelDescription/heli_controller.xml` by default), through the project's
//!   one XML reader and writer (`model_description::set_start_values`), so the FMU built next
//!   ships them as its defaults;
//! - [`write_parameter_set`]: a named parameter set (JSON), such as the committed claims set
//!   `experiments/claims_set.json` that the cases, the sweep and the tests apply on top of the
//!   FMU's defaults; [`plant_parameter_set`] is the robustness tuning for a plant FMU with the
//!   controller nominal parameters that reproduce its linearisation (`--plant --write-set`).
//!
//! Parameter-set file (one object): `objective`, `note`, `controller_start` (FMU start values
//! by variable name, in the order of the gains), `design` (the design variables) and
//! `achieved` (the claims as the design command saw them, for reading only: the tests
//! recompute every one).

use std::path::Path;

use heli_models::controller::PiSfbGains;
use serde_json::{Map, Value, json};

use crate::claims::{Assessment, ClaimsProblem, check_claims};
use crate::robust;

/// Writes `gains` as start values into the model description at `path`.
pub fn write_gains(path: &Path, gains: &PiSfbGains) -> Result<(), String> {
    let values: Vec<(String, f64)> = gains
        .start_values()
        .into_iter()
        .map(|(name, v)| (name.to_string(), v))
        .collect();
    write_start_values(path, &values)
}

/// Writes `values` (Real start values by variable name) into the model description at `path`.
pub fn write_start_values(path: &Path, values: &[(String, f64)]) -> Result<(), String> {
    let xml =
        std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    let edited = model_description::set_start_values(&xml, values)
        .map_err(|e| format!("editing {}: {e}", path.display()))?;
    std::fs::write(path, edited).map_err(|e| format!("writing {}: {e}", path.display()))
}

/// The controller start values of a parameter-set file (its `controller_start`), by name.
pub fn read_parameter_set(path: &Path) -> Result<Vec<(String, f64)>, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    let set: Value = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let start = set
        .get("controller_start")
        .and_then(Value::as_object)
        .ok_or_else(|| format!("{}: no controller_start object", path.display()))?;
    start
        .iter()
        .map(|(name, v)| {
            v.as_f64()
                .filter(|x| x.is_finite())
                .map(|x| (name.clone(), x))
                .ok_or_else(|| format!("{}: {name} is not a finite number", path.display()))
        })
        .collect()
}

/// A JSON number for a finite f64 (null otherwise).
fn number(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

/// The claims design's parameter set, as JSON text.
pub fn claims_parameter_set(problem: &ClaimsProblem, a: &Assessment) -> String {
    let mut start = Map::new();
    for (name, value) in a.design.start_values(&a.gains) {
        if let heli_models::cases::StartValue::Real(x) = value {
            start.insert(name, number(x));
        }
    }
    let d = &a.design;
    let achieved: Vec<Value> = check_claims(problem, a)
        .iter()
        .map(|c| {
            json!({"claim": c.claim, "required": c.required, "achieved": c.achieved, "met": c.met})
        })
        .collect();
    let set = json!({
        "objective": "claims",
        "note": "written by `cargo xtask design --objective claims --write-set PATH`; controller_start are heli_controller.fmu start values (mode pi_sfb_pio)",
        "controller_start": start,
        "design": {
            "q_position": [number(d.q_position[0]), number(d.q_position[1])],
            "q_integral": [number(d.q_integral[0]), number(d.q_integral[1])],
            "decay": number(d.decay),
            "b": [number(d.b[0]), number(d.b[1])],
        },
        "achieved": achieved,
    });
    let mut text = serde_json::to_string_pretty(&set).unwrap_or_default();
    text.push('\n');
    text
}

/// The robust design's parameter set, as JSON text: its start values, design variables and
/// worst case on the plants it was checked on (for reading only).
pub fn robust_parameter_set(a: &robust::Assessment) -> String {
    let mut start = Map::new();
    for (name, value) in a.design.start_values(&a.gains) {
        if let heli_models::cases::StartValue::Real(x) = value {
            start.insert(name, number(x));
        }
    }
    let d = &a.design;
    let w = &a.worst;
    let pair = |e: &[robust::Extreme; 2]| json!([number(e[0].value), number(e[1].value)]);
    let set = json!({
        "objective": "robust",
        "note": "written by `cargo xtask design --objective robust --write-set PATH`; controller_start are heli_controller.fmu start values (mode pi_sfb_pio)",
        "controller_start": start,
        "design": {
            "q_position": [number(d.lqi.q_position[0]), number(d.lqi.q_position[1])],
            "q_rate": [number(d.q_rate[0]), number(d.q_rate[1])],
            "q_integral": [number(d.lqi.q_integral[0]), number(d.lqi.q_integral[1])],
            "decay": number(d.lqi.decay),
            "b": [number(d.lqi.b[0]), number(d.lqi.b[1])],
            "observer_weight": number(d.observer_weight),
            "observer_decay": number(d.observer_decay),
            "T_aw": number(d.t_aw),
        },
        "achieved": {
            "plants": w.plants,
            "gamma": number(a.gamma),
            "worst_overshoot_percent": pair(&w.overshoot_percent),
            "worst_settling_time": pair(&w.settling_time),
            "worst_late_error": pair(&w.late_error),
            "runs_not_completed": w.failures,
        },
    });
    let mut text = serde_json::to_string_pretty(&set).unwrap_or_default();
    text.push('\n');
    text
}

/// The robustness tuning for a plant FMU (`--plant PATH --write-set PATH`), as JSON text: the
/// tuned gains and the controller's nominal parameters that reproduce the FMU's linearisation
/// (its observer model and its gravity feed-forward), with the linearisation's operating point
/// and J for reading only.
pub fn plant_parameter_set(
    plant: &str,
    gains: &PiSfbGains,
    nominal: &heli_models::params::HeliParams,
    u0: [f64; 2],
    j: f64,
) -> String {
    let mut start = Map::new();
    for (name, v) in gains.start_values() {
        start.insert(name.to_string(), number(v));
    }
    for (name, v) in heli_models::params::HeliParams::NAMES
        .iter()
        .zip(nominal.to_array())
    {
        start.insert(name.to_string(), number(v));
    }
    let set = json!({
        "objective": "robustness",
        "note": format!("written by `cargo xtask design --plant {plant} --write-set PATH`: the paper's robustness tuning on the linearisation of that plant FMU; the nominal parameters K_pp ... g make the controller's observer model and gravity feed-forward equal to the linearisation and its input equilibrium (J_p, J_y, m, l kept at the controller's defaults); the other controller parameters (b, T_aw, limits) stay at the FMU's defaults. controller_start are heli_controller.fmu start values (mode pi_sfb_pio)"),
        "controller_start": start,
        "achieved": {
            "plant_fmu": plant,
            "input_equilibrium_V": [number(u0[0]), number(u0[1])],
            "J": number(j),
        },
    });
    let mut text = serde_json::to_string_pretty(&set).unwrap_or_default();
    text.push('\n');
    text
}

/// Writes `text` (a parameter set) to `path`, creating its folder.
pub fn write_parameter_set(path: &Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    }
    std::fs::write(path, text).map_err(|e| format!("writing {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gains written into a copy of the real controller description are read back by the
    /// project's reader as the new start values; nothing else of the file changes.
    #[test]
    fn gains_are_written_into_a_copy_of_the_description() {
        let source = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../modelDescription/heli_controller.xml");
        let original = std::fs::read_to_string(&source).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("heli_controller.xml");
        std::fs::write(&path, &original).unwrap();
        let v: [f64; 24] = std::array::from_fn(|i| 0.1 * i as f64 - 1.05);
        let gains = PiSfbGains::from_vector(&v);
        write_gains(&path, &gains).unwrap();
        let written = std::fs::read_to_string(&path).unwrap();
        let md = model_description::load(&path).unwrap();
        for (name, value) in gains.start_values() {
            let start = md.variable(name).unwrap().start.as_deref().unwrap();
            assert_eq!(start.parse::<f64>().unwrap(), value, "{name}");
        }
        // Only start attributes changed: the same lines, and the other lines identical.
        assert_eq!(written.lines().count(), original.lines().count());
        for (a, b) in original.lines().zip(written.lines()) {
            if a != b {
                assert!(a.contains("start=") && b.contains("start="), "{a} / {b}");
            }
        }
    }
}
