//! The paper's cases, the plant models they run on and the named controllers, as defined once in
//! `experiments/cases.toml` (read here and by the Python fmpy driver), and the committed
//! parameter sets they refer to (`experiments/*.json`). Both files are compiled in, so every
//! tool of the project runs the same experiments; a malformed file fails the unit tests below.

use std::collections::BTreeMap;
use std::sync::LazyLock;

use serde::Deserialize;

const CASES_TOML: &str = include_str!("../experiments/cases.toml");

/// The parameter sets `cases.toml` may name, by file name (relative to `experiments/`).
const PARAMETER_SETS: [(&str, &str); 2] = [
    (
        "claims_set.json",
        include_str!("../experiments/claims_set.json"),
    ),
    (
        "paper_set.json",
        include_str!("../experiments/paper_set.json"),
    ),
];

/// A start value of an FMU variable: a Real, a Boolean, or an Enumeration item by name.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum StartValue {
    Boolean(bool),
    Real(f64),
    Item(String),
}

/// Start values by variable name.
pub type StartValues = BTreeMap<String, StartValue>;

/// An input disturbance: `value` (V, added to [V_p, V_y]) for t >= `onset` (s).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    pub value: [f64; 2],
    pub onset: f64,
}

impl Disturbance {
    /// d(t): the value from the onset on, 0 before.
    pub fn at(&self, t: f64) -> [f64; 2] {
        if t >= self.onset {
            self.value
        } else {
            [0.0, 0.0]
        }
    }
}

/// A plant model the cases run on (the plant FMU's `linear` switch, and what the controller
/// does about gravity there).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plant {
    pub name: String,
    pub title: String,
    #[serde(default)]
    pub plant_start: StartValues,
    #[serde(default)]
    pub controller_start: StartValues,
}

/// A controller of the comparisons: a mode of the controller FMU with its parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    pub name: String,
    pub title: String,
    #[serde(default)]
    pub controller_start: StartValues,
    /// A committed parameter set (file name in `experiments/`) applied on top.
    pub parameter_set: Option<String>,
}

/// One of the paper's runs.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// A short name for files and command lines.
    pub key: String,
    pub title: String,
    /// The step reference [pitch, yaw] (rad) from t = 0.
    pub reference: [f64; 2],
    pub disturbance: Option<Disturbance>,
    /// Factor on the ten physical plant parameters (not g); the controller keeps its nominal
    /// model.
    #[serde(default = "one")]
    pub parameter_scale: f64,
    /// The plant models this case runs on (every plant when absent).
    pub plants: Option<Vec<String>>,
    #[serde(default)]
    pub plant_start: StartValues,
    #[serde(default)]
    pub controller_start: StartValues,
}

fn one() -> f64 {
    1.0
}

impl Case {
    /// The window [onset, t_stop] of the disturbance-rejection metrics, if the case has one.
    pub fn window(&self, t_stop: f64) -> Option<(f64, f64)> {
        self.disturbance.map(|d| (d.onset, t_stop))
    }

    /// d(t) of this case.
    pub fn disturbance_at(&self, t: f64) -> [f64; 2] {
        self.disturbance.map_or([0.0, 0.0], |d| d.at(t))
    }

    pub fn runs_on(&self, plant: &str) -> bool {
        self.plants
            .as_ref()
            .is_none_or(|p| p.iter().any(|name| name == plant))
    }
}

/// Everything in `experiments/cases.toml`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiments {
    /// Length of every run (s).
    pub t_stop: f64,
    /// Communication step of every co-simulation (s).
    pub step: f64,
    /// The physical parameters the uncertainty cases scale and the sweep draws (checked to be
    /// the first [`UNCERTAIN`](crate::params::UNCERTAIN) of `HeliParams::NAMES`, the order of
    /// every parameter array).
    pub uncertain_parameters: Vec<String>,
    pub plants: Vec<Plant>,
    pub controllers: Vec<Controller>,
    pub cases: Vec<Case>,
}

/// A parameter set file: FMU start values of the controller, by name.
#[derive(Debug, Clone, PartialEq, Deserialize)]
struct ParameterSet {
    controller_start: BTreeMap<String, f64>,
}

impl Experiments {
    fn parse() -> Result<Experiments, String> {
        let e: Experiments =
            toml::from_str(CASES_TOML).map_err(|err| format!("experiments/cases.toml: {err}"))?;
        let names = &crate::params::HeliParams::NAMES[..crate::params::UNCERTAIN];
        if e.uncertain_parameters != names {
            return Err(format!(
                "experiments/cases.toml: uncertain_parameters must be {names:?} (the order of the parameter arrays)"
            ));
        }
        for c in &e.controllers {
            if let Some(set) = &c.parameter_set {
                parameter_set(set)?;
            }
        }
        for case in &e.cases {
            for plant in case.plants.iter().flatten() {
                if !e.plants.iter().any(|p| &p.name == plant) {
                    return Err(format!("case {} names an unknown plant {plant}", case.key));
                }
            }
        }
        Ok(e)
    }

    pub fn plant(&self, name: &str) -> Result<&Plant, String> {
        self.plants.iter().find(|p| p.name == name).ok_or_else(|| {
            format!(
                "unknown plant {name:?} (known: {})",
                names(self.plants.iter().map(|p| p.name.as_str()))
            )
        })
    }

    pub fn controller(&self, name: &str) -> Result<&Controller, String> {
        self.controllers
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| {
                format!(
                    "unknown controller {name:?} (known: {})",
                    self.controller_names().join(", ")
                )
            })
    }

    pub fn case(&self, key: &str) -> Result<&Case, String> {
        self.cases.iter().find(|c| c.key == key).ok_or_else(|| {
            format!(
                "unknown case {key:?} (known: {})",
                names(self.cases.iter().map(|c| c.key.as_str()))
            )
        })
    }

    pub fn controller_names(&self) -> Vec<&str> {
        self.controllers.iter().map(|c| c.name.as_str()).collect()
    }
}

fn names<'a>(items: impl Iterator<Item = &'a str>) -> String {
    items.collect::<Vec<_>>().join(", ")
}

/// The experiments of `experiments/cases.toml` (parsed once; the unit tests parse it too, so a
/// malformed file never reaches a run).
pub fn experiments() -> &'static Experiments {
    static PARSED: LazyLock<Experiments> =
        LazyLock::new(|| Experiments::parse().unwrap_or_else(|e| panic!("{e}")));
    &PARSED
}

/// The controller start values of the committed parameter set `file`, by variable name.
pub fn parameter_set(file: &str) -> Result<BTreeMap<String, f64>, String> {
    let (_, text) = PARAMETER_SETS
        .iter()
        .find(|(name, _)| *name == file)
        .ok_or_else(|| format!("unknown parameter set {file:?} (not in experiments/)"))?;
    let set: ParameterSet =
        serde_json::from_str(text).map_err(|e| format!("experiments/{file}: {e}"))?;
    if let Some((name, _)) = set.controller_start.iter().find(|(_, v)| !v.is_finite()) {
        return Err(format!("experiments/{file}: {name} is not finite"));
    }
    Ok(set.controller_start)
}

impl Controller {
    /// The controller's start values: its own, then its parameter set's.
    pub fn start_values(&self) -> StartValues {
        let mut start = self.controller_start.clone();
        if let Some(file) = &self.parameter_set {
            // Checked when the experiments were parsed.
            let set = parameter_set(file).unwrap_or_default();
            start.extend(set.into_iter().map(|(k, v)| (k, StartValue::Real(v))));
        }
        start
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_experiments_file_parses() {
        let e = Experiments::parse().unwrap();
        assert_eq!((e.t_stop, e.step), (10.0, 1e-3));
        assert_eq!(
            e.controller_names(),
            ["pi_sfb_pio", "paper", "lqr", "claims"]
        );
        let keys: Vec<&str> = e.cases.iter().map(|c| c.key.as_str()).collect();
        assert_eq!(
            keys,
            [
                "nominal",
                "disturbance",
                "uncertainty_plus20",
                "uncertainty_minus20",
                "hardware_step_saturated"
            ]
        );
        let d = e.case("disturbance").unwrap();
        assert_eq!(d.disturbance_at(2.999), [0.0, 0.0]);
        assert_eq!(d.disturbance_at(3.0), [1.0, 1.0]);
        assert_eq!(d.window(10.0), Some((3.0, 10.0)));
        let hw = e.case("hardware_step_saturated").unwrap();
        assert!(hw.runs_on("nonlinear") && !hw.runs_on("linear"));
        assert_eq!(
            hw.plant_start.get("saturation"),
            Some(&StartValue::Boolean(true))
        );
        assert_eq!(
            e.controller("lqr").unwrap().controller_start.get("mode"),
            Some(&StartValue::Item("lqr".into()))
        );
        assert!(e.controller("proposed").is_err());
    }

    /// Every start value names a variable of its FMU, with a value of the variable's type.
    #[test]
    fn start_values_name_fmu_variables() {
        use crate::generated::{heli_controller, heli_plant};
        use fmu_model::{ModelInfo, VarKind};
        let check = |info: &ModelInfo, values: &StartValues| {
            for (name, value) in values {
                let v = info
                    .variable_by_name(name)
                    .unwrap_or_else(|| panic!("{} has no variable {name}", info.model_identifier));
                let fits = match value {
                    StartValue::Real(_) => v.kind == VarKind::Real,
                    StartValue::Boolean(_) => v.kind == VarKind::Boolean,
                    StartValue::Item(item) => v.item_value(item).is_some(),
                };
                assert!(fits, "{name} = {value:?}");
            }
        };
        let e = experiments();
        for p in &e.plants {
            check(&heli_plant::INFO, &p.plant_start);
            check(&heli_controller::INFO, &p.controller_start);
        }
        for c in &e.controllers {
            check(&heli_controller::INFO, &c.start_values());
        }
        for c in &e.cases {
            check(&heli_plant::INFO, &c.plant_start);
            check(&heli_controller::INFO, &c.controller_start);
        }
    }

    #[test]
    fn the_claims_set_has_every_gain_and_the_setpoint_weights() {
        let set = parameter_set("claims_set.json").unwrap();
        for required in [
            "K1[1,1]", "K1[2,4]", "kp[1]", "ki[2]", "Lp[4,2]", "Li[2,2]", "b[1]", "b[2]", "T_aw",
        ] {
            assert!(set.contains_key(required), "missing {required}");
        }
        assert!(parameter_set("nope.json").is_err());
    }
}
