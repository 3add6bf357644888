//! `dist/heli_closed_loop.ssp` and `dist/heli_closed_loop_io.ssp`: the closed loop plant +
//! controller as SSP 1.0 archives (System Structure and Parameterization). `heli_closed_loop.ssp`
//! runs unchanged in fmpy (`fmpy.ssp.simulate`), libcosim (`libcosimpy`), Ecos (`ecospy`) and
//! OMSimulator; `heli_closed_loop_io.ssp` adds system-level inputs and outputs for importers
//! that drive a system's own connectors (fmpy's `input=`, OMSimulator), which libcosim and Ecos
//! refuse. docs/hosts.md says how each engine runs them.
//!
//! Archive layout: `SystemStructure.ssd`, `resources/heli_plant.fmu`,
//! `resources/heli_controller.fmu` (copies of the FMUs in `dist/`) and one SSP parameter set
//! `resources/<controller>.ssv` per named controller of `experiments/cases.toml`.
//!
//! The system `heli_closed_loop` has two components, `plant` and `controller`, connected as
//! plant outputs (pitch, yaw, pitch_rate, yaw_rate) -> controller measurement inputs of the same
//! names, and controller outputs V_p, V_y -> plant inputs V_p, V_y. Every connection joins two
//! components: libcosim's and Ecos's SSD readers require `startElement` and `endElement` (the
//! standard lets them be left out for the system's own connectors), so only the `_io` variant
//! has system connectors: inputs `d_p`, `d_y` (V) feeding the plant's input disturbances and
//! outputs `pitch`, `yaw` (rad) and `V_p`, `V_y` (V).
//!
//! Parameters: each `.ssv` holds the nominal case's references (`pitch_ref`, `yaw_ref`, 1 rad)
//! and the start values of one named controller ([`parameter_sets`]). The controller component
//! binds the set of the first `[[controllers]]` entry (`pi_sfb_pio`), so the nominal step of the
//! paper runs out of the box; the binding is on the component, not the system, because
//! libcosim and Ecos apply component bindings only. Exactly one set is bound: the standard
//! applies every binding of an element (OMSimulator does), so binding all would leave the last
//! one in force. The other sets are applied by the importer (docs/hosts.md). Every other
//! variable keeps its FMU default (nonlinear plant, gravity feed-forward on).
//!
//! DefaultExperiment 0..10 s. Step 1 ms: in the OMSimulator annotation of the system (a
//! fixed-step master) and in the Open Simulation Platform annotation of the DefaultExperiment
//! (libcosim's fixed-step algorithm). The latter also keeps OMSimulator 3.0 from warning
//! "Wrong/deprecated content detected": its reader (`Model::importFromSnapshot`,
//! src/OMSimulatorLib/Model.cpp) warns when a DefaultExperiment has no `ssc:Annotation`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use heli_models::cases::{self, StartValue};
use heli_models::experiment::{MEASUREMENTS, PLANT_INPUTS, REFERENCES};
use model_description::{Kind, ModelDescription};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

use crate::paths;

/// Name of the system (and of the archive in `dist/`, without the extension).
pub const NAME: &str = "heli_closed_loop";
/// Instance name and FMU model identifier of the plant component.
const PLANT: (&str, &str) = ("plant", "heli_plant");
/// Instance name and FMU model identifier of the controller component.
const CONTROLLER: (&str, &str) = ("controller", "heli_controller");

/// The plant's inputs [V_p, V_y, d_p, d_y]: the voltages from the controller, the disturbances
/// (from the system's inputs in the `_io` variant).
const VOLTAGES: [&str; 2] = [PLANT_INPUTS[0], PLANT_INPUTS[1]];
const DISTURBANCES: [&str; 2] = [PLANT_INPUTS[2], PLANT_INPUTS[3]];
/// Controller outputs exposed as connectors besides the voltages (for plotting in an importer).
const ESTIMATES: [&str; 4] = ["u_p", "u_y", "d_p_hat", "d_y_hat"];
/// The plant outputs the `_io` variant exposes as system outputs.
const ANGLES: [&str; 2] = ["pitch", "yaw"];

/// The two archives: the same system, with or without connectors of its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// Connections between components only: runs in fmpy, libcosim, Ecos and OMSimulator.
    Components,
    /// Plus the system connectors `d_p`, `d_y` (inputs) and `pitch`, `yaw`, `V_p`, `V_y`
    /// (outputs), for importers that drive a system's inputs (fmpy's `input=`).
    SystemPorts,
}

impl Variant {
    pub const ALL: [Variant; 2] = [Variant::Components, Variant::SystemPorts];

    /// File name of the archive in `dist/`.
    pub fn file_name(self) -> String {
        match self {
            Variant::Components => format!("{NAME}.ssp"),
            Variant::SystemPorts => format!("{NAME}_io.ssp"),
        }
    }
}

/// The case whose references the parameter sets carry.
fn nominal_case() -> &'static cases::Case {
    cases::experiments()
        .case("nominal")
        .expect("experiments/cases.toml has the nominal case")
}

/// A typed SSP parameter value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// One SSP parameter set (`resources/<name>.ssv`): parameters of the controller component, by
/// variable name.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSet {
    pub name: String,
    pub parameters: Vec<(String, Value)>,
}

impl ParameterSet {
    /// Path of its file inside the archive.
    pub fn resource(&self) -> String {
        format!("resources/{}.ssv", self.name)
    }
}

/// A start value of `experiments/cases.toml` as a typed parameter of `description`'s variable
/// `name`. An Enumeration item is written as the value of the item on the Integer variable
/// `<name>_number` (the controller's `mode_number` for `mode`): libcosim ignores Enumeration
/// variables and refuses `ssv:Enumeration` parameters.
fn parameter(
    description: &ModelDescription,
    name: &str,
    value: &StartValue,
) -> Result<(String, Value)> {
    let v = description
        .variable(name)
        .with_context(|| format!("{} has no variable {name}", description.model_identifier))?;
    if !matches!(v.causality.as_str(), "parameter" | "input") {
        bail!("{name} is not a parameter or an input: a parameter set cannot set it");
    }
    Ok(match (value, v.kind) {
        (StartValue::Real(x), Kind::Real) => (name.to_string(), Value::Real(*x)),
        (StartValue::Real(x), Kind::Integer) if x.fract() == 0.0 && x.abs() < 2e9 => {
            (name.to_string(), Value::Integer(*x as i32))
        }
        (StartValue::Boolean(b), Kind::Boolean) => (name.to_string(), Value::Boolean(*b)),
        (StartValue::Item(item), Kind::Enumeration) => {
            let ty = v
                .declared_type
                .as_deref()
                .and_then(|t| description.enum_type(t))
                .with_context(|| format!("{name} has no Enumeration type"))?;
            let (_, number) =
                ty.items.iter().find(|(n, _)| n == item).with_context(|| {
                    format!("{item} is not an item of {name}'s type {}", ty.name)
                })?;
            let twin = format!("{name}_number");
            match description.variable(&twin) {
                Some(t) if t.kind == Kind::Integer && t.causality == "parameter" => {
                    (twin, Value::Integer(*number))
                }
                _ => bail!(
                    "{name} is an Enumeration and {} has no Integer parameter {twin} to carry it \
                     (libcosim cannot set Enumerations)",
                    description.model_identifier
                ),
            }
        }
        (other, kind) => bail!("{name} is a {} and cannot take {other:?}", kind.as_str()),
    })
}

/// One parameter set per named controller of `experiments/cases.toml`, in its order, named
/// after it: the nominal case's references, then the controller's start values (its own and
/// its committed parameter set's). A controller added to the file gets its set here.
pub fn parameter_sets(controller: &ModelDescription) -> Result<Vec<ParameterSet>> {
    let references = REFERENCES
        .iter()
        .zip(nominal_case().reference)
        .map(|(n, r)| (n.to_string(), Value::Real(r)));
    let references: Vec<_> = references.collect();
    cases::experiments()
        .controllers
        .iter()
        .map(|c| {
            let mut parameters = references.clone();
            for (name, value) in &c.start_values() {
                let p = parameter(controller, name, value)
                    .with_context(|| format!("parameter set of controller {}", c.name))?;
                parameters.push(p);
            }
            Ok(ParameterSet {
                name: c.name.clone(),
                parameters,
            })
        })
        .collect()
}

/// The text of a parameter set file (SSP 1.0 `SystemStructureParameterValues`).
pub fn ssv(set: &ParameterSet) -> String {
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<!-- Controller {} of experiments/cases.toml with the references of its nominal case, as\n\
         \x20    start values of the controller component. Written by `cargo xtask dist`; see packaging/src/ssp.rs. -->\n",
        set.name
    ));
    x.push_str(&format!(
        "<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"{}\">\n  <ssv:Parameters>\n",
        set.name
    ));
    for (name, value) in &set.parameters {
        let typed = match value {
            Value::Real(v) => format!("<ssv:Real value=\"{v:?}\"/>"),
            Value::Integer(v) => format!("<ssv:Integer value=\"{v}\"/>"),
            Value::Boolean(v) => format!("<ssv:Boolean value=\"{v}\"/>"),
        };
        x.push_str(&format!(
            "    <ssv:Parameter name=\"{name}\">{typed}</ssv:Parameter>\n"
        ));
    }
    x.push_str("  </ssv:Parameters>\n</ssv:ParameterSet>\n");
    x
}

/// One FMU to embed: its model description (to check the connectors) and the archive bytes.
pub struct Fmu<'a> {
    pub model_description: &'a str,
    pub archive: &'a [u8],
}

struct Component<'a> {
    name: &'a str,
    model: &'a str,
    inputs: Vec<&'a str>,
    outputs: Vec<&'a str>,
}

/// Every connector must name a variable of the FMU with the matching causality.
fn check_connectors(c: &Component<'_>, description: &ModelDescription) -> Result<()> {
    if description.model_identifier != c.model {
        bail!(
            "component {} expects model {}, found {}",
            c.name,
            c.model,
            description.model_identifier
        );
    }
    let wanted = c
        .inputs
        .iter()
        .map(|n| (*n, "input"))
        .chain(c.outputs.iter().map(|n| (*n, "output")))
        .chain(
            REFERENCES
                .iter()
                .filter(|_| c.name == CONTROLLER.0)
                .map(|n| (*n, "input")),
        );
    for (name, causality) in wanted {
        match description.variables.iter().find(|v| v.name == name) {
            Some(v) if v.causality == causality => {}
            Some(v) => bail!(
                "{}.{name} has causality {}, the SSD needs {causality}",
                c.model,
                v.causality
            ),
            None => bail!("{} has no variable {name}", c.model),
        }
    }
    Ok(())
}

fn connector(out: &mut String, indent: &str, name: &str, kind: &str) {
    out.push_str(&format!(
        "{indent}<ssd:Connector name=\"{name}\" kind=\"{kind}\"><ssc:Real/></ssd:Connector>\n"
    ));
}

fn connection(out: &mut String, from: (Option<&str>, &str), to: (Option<&str>, &str)) {
    let mut s = String::from("      <ssd:Connection");
    if let Some(e) = from.0 {
        s.push_str(&format!(" startElement=\"{e}\""));
    }
    s.push_str(&format!(" startConnector=\"{}\"", from.1));
    if let Some(e) = to.0 {
        s.push_str(&format!(" endElement=\"{e}\""));
    }
    s.push_str(&format!(" endConnector=\"{}\"/>\n", to.1));
    out.push_str(&s);
}

/// The components of `variant`. Every input connector is connected: fmpy 0.3.32 wires an input
/// connector that no connection reaches to the source of the connection found before it, so
/// the plant's disturbance inputs are connectors only where the system inputs feed them.
fn components(variant: Variant) -> [Component<'static>; 2] {
    let disturbances: &[&str] = match variant {
        Variant::Components => &[],
        Variant::SystemPorts => &DISTURBANCES,
    };
    [
        Component {
            name: PLANT.0,
            model: PLANT.1,
            inputs: VOLTAGES.iter().chain(disturbances).copied().collect(),
            outputs: MEASUREMENTS.to_vec(),
        },
        Component {
            name: CONTROLLER.0,
            model: CONTROLLER.1,
            inputs: MEASUREMENTS.to_vec(),
            outputs: VOLTAGES.iter().chain(ESTIMATES.iter()).copied().collect(),
        },
    ]
}

/// The text of `SystemStructure.ssd` of `variant`, the controller bound to `bound` (a set
/// file in the archive).
pub fn system_structure(variant: Variant, bound: &ParameterSet) -> String {
    let step_size = cases::experiments().step;
    let ports = variant == Variant::SystemPorts;
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(
        "<!-- The closed loop of the Quanser 2-DOF helicopter (heli_plant.fmu) and its PI-SFB + PIO / LQR\n\
         \x20    controller (heli_controller.fmu). Written by `cargo xtask dist`; see packaging/src/ssp.rs. -->\n",
    );
    x.push_str(&format!(
        "<ssd:SystemStructureDescription\n\
         \x20 xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\"\n\
         \x20 xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\"\n\
         \x20 xmlns:oms=\"https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd\"\n\
         \x20 xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\"\n\
         \x20 name=\"{NAME}\" version=\"1.0\"\n\
         \x20 description=\"Quanser 2-DOF helicopter with its PI-SFB + PIO controller: the nominal step r = [1, 1] rad of Mohammed et al. (2024)\"\n\
         \x20 generationTool=\"heli-fmu (cargo xtask dist)\">\n"
    ));
    x.push_str(&format!("  <ssd:System name=\"{NAME}\">\n"));
    if ports {
        x.push_str("    <ssd:Connectors>\n");
        for d in DISTURBANCES {
            connector(&mut x, "      ", d, "input");
        }
        for y in ANGLES.iter().chain(VOLTAGES.iter()) {
            connector(&mut x, "      ", y, "output");
        }
        x.push_str("    </ssd:Connectors>\n");
    }
    x.push_str("    <ssd:Elements>\n");
    for c in &components(variant) {
        x.push_str(&format!(
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\">\n        <ssd:Connectors>\n",
            c.name, c.model
        ));
        for i in &c.inputs {
            connector(&mut x, "          ", i, "input");
        }
        for o in &c.outputs {
            connector(&mut x, "          ", o, "output");
        }
        x.push_str("        </ssd:Connectors>\n");
        if c.name == CONTROLLER.0 {
            x.push_str(&format!(
                "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding type=\"application/x-ssp-parameter-set\" source=\"{}\"/>\n        </ssd:ParameterBindings>\n",
                bound.resource()
            ));
        }
        x.push_str("      </ssd:Component>\n");
    }
    x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for m in MEASUREMENTS {
        connection(&mut x, (Some(PLANT.0), m), (Some(CONTROLLER.0), m));
    }
    for v in VOLTAGES {
        connection(&mut x, (Some(CONTROLLER.0), v), (Some(PLANT.0), v));
    }
    if ports {
        for d in DISTURBANCES {
            connection(&mut x, (None, d), (Some(PLANT.0), d));
        }
        for y in ANGLES {
            connection(&mut x, (Some(PLANT.0), y), (None, y));
        }
        for v in VOLTAGES {
            connection(&mut x, (Some(CONTROLLER.0), v), (None, v));
        }
    }
    x.push_str("    </ssd:Connections>\n");
    x.push_str(&format!(
        "    <ssd:Annotations>\n      <ssc:Annotation type=\"org.openmodelica\">\n        <oms:Annotations>\n\
         \x20         <oms:SimulationInformation>\n\
         \x20           <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{step_size:?}\"/>\n\
         \x20         </oms:SimulationInformation>\n        </oms:Annotations>\n      </ssc:Annotation>\n\
         \x20   </ssd:Annotations>\n"
    ));
    x.push_str("  </ssd:System>\n");
    x.push_str(&format!(
        "  <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{:?}\">\n\
         \x20   <ssd:Annotations>\n      <ssc:Annotation type=\"com.opensimulationplatform\">\n\
         \x20       <osp:Algorithm>\n          <osp:FixedStepAlgorithm baseStepSize=\"{step_size:?}\"/>\n\
         \x20       </osp:Algorithm>\n      </ssc:Annotation>\n    </ssd:Annotations>\n\
         \x20 </ssd:DefaultExperiment>\n",
        cases::experiments().t_stop
    ));
    x.push_str("</ssd:SystemStructureDescription>\n");
    x
}

/// Check both FMUs against the connectors of the SSD, then write the archive of `variant` to
/// `path`.
pub fn write(path: &Path, variant: Variant, plant: &Fmu<'_>, controller: &Fmu<'_>) -> Result<()> {
    for (fmu, component) in [plant, controller]
        .into_iter()
        .zip(components(variant).iter())
    {
        let description = model_description::parse(fmu.model_description)?;
        check_connectors(component, &description).with_context(|| {
            format!(
                "the SSD does not match the FMU of component {}",
                component.name
            )
        })?;
    }
    let sets = parameter_sets(&model_description::parse(controller.model_description)?)?;
    let bound = sets
        .first()
        .context("experiments/cases.toml names no controller")?;
    // Temporary name + rename: never a half-written archive; the process id keeps concurrent
    // dist runs apart.
    let tmp = path.with_extension(format!("ssp.partial-{}", std::process::id()));
    let file =
        std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut zip = ZipWriter::new(file);
    let deflated = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .unix_permissions(0o644);
    // The FMUs are zip files already: store them as they are.
    let stored = deflated.compression_method(CompressionMethod::Stored);
    zip.start_file("SystemStructure.ssd", deflated)?;
    zip.write_all(system_structure(variant, bound).as_bytes())?;
    for (fmu, (_, model)) in [(plant, PLANT), (controller, CONTROLLER)] {
        zip.start_file(format!("resources/{model}.fmu"), stored)?;
        zip.write_all(fmu.archive)?;
    }
    for set in &sets {
        zip.start_file(set.resource(), deflated)?;
        zip.write_all(ssv(set).as_bytes())?;
    }
    zip.finish()?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Write both archives and the loose parameter sets to `dist/` from the FMUs just written there
/// (and their model descriptions in `modelDescription/`). Returns nothing, with a note, if an
/// FMU is missing.
pub fn write_dist() -> Result<Vec<PathBuf>> {
    let mut parts = Vec::new();
    for (_, model) in [PLANT, CONTROLLER] {
        let fmu = paths::dist().join(format!("{model}.fmu"));
        let xml = paths::model_descriptions().join(format!("{model}.xml"));
        if !fmu.is_file() {
            eprintln!(
                "xtask: the SSPs in {} are not written: {} is missing",
                paths::dist().display(),
                fmu.display()
            );
            return Ok(Vec::new());
        }
        let archive = std::fs::read(&fmu).with_context(|| format!("reading {}", fmu.display()))?;
        let description =
            std::fs::read_to_string(&xml).with_context(|| format!("reading {}", xml.display()))?;
        parts.push((description, archive));
    }
    let fmu = |i: usize| Fmu {
        model_description: &parts[i].0,
        archive: &parts[i].1,
    };
    let mut written = Vec::new();
    for variant in Variant::ALL {
        let out = paths::dist().join(variant.file_name());
        write(&out, variant, &fmu(0), &fmu(1))?;
        written.push(out);
    }
    // The same parameter sets as loose files, for hosts that apply a set to their own system
    // (fmpy's read_ssv, OMSimulator's importSSV-style calls, libcosim, Ecos).
    let dir = paths::dist().join(PARAMETER_SETS_DIR);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    for set in parameter_sets(&model_description::parse(&parts[1].0)?)? {
        let out = dir.join(format!("{}.ssv", set.name));
        std::fs::write(&out, ssv(&set)).with_context(|| format!("writing {}", out.display()))?;
        written.push(out);
    }
    Ok(written)
}

/// The folder of `dist/` that holds each named controller's parameter set as a loose `.ssv`
/// (byte-identical to the `resources/<name>.ssv` inside the SSPs).
pub const PARAMETER_SETS_DIR: &str = "parameter_sets";

#[cfg(test)]
mod tests {
    use super::*;

    fn controller_description() -> ModelDescription {
        let path = paths::model_descriptions().join(format!("{}.xml", CONTROLLER.1));
        model_description::parse(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    #[test]
    fn every_connection_ends_at_a_declared_connector() {
        let sets = parameter_sets(&controller_description()).unwrap();
        for variant in Variant::ALL {
            let ssd = system_structure(variant, &sets[0]);
            for m in MEASUREMENTS {
                assert!(ssd.contains(&format!(
                    "startElement=\"plant\" startConnector=\"{m}\" endElement=\"controller\" endConnector=\"{m}\""
                )));
            }
            for v in VOLTAGES {
                assert!(ssd.contains(&format!(
                    "startElement=\"controller\" startConnector=\"{v}\" endElement=\"plant\" endConnector=\"{v}\""
                )));
            }
            assert!(ssd.contains("source=\"resources/pi_sfb_pio.ssv\""));
            assert!(
                ssd.contains("<oms:FixedStepMaster description=\"oms-ma\" stepSize=\"0.001\"/>")
            );
            assert!(ssd.contains("<osp:FixedStepAlgorithm baseStepSize=\"0.001\"/>"));
            assert!(ssd.contains("stopTime=\"10.0\""));
            // libcosim and Ecos need both ends of a connection named: only the _io variant has
            // connections to the system's own connectors.
            let open_ended = ssd
                .lines()
                .filter(|l| l.contains("<ssd:Connection ") && !l.contains("startElement"))
                .count();
            assert_eq!(
                open_ended,
                if variant == Variant::SystemPorts {
                    2
                } else {
                    0
                }
            );
        }
    }

    #[test]
    fn one_parameter_set_per_named_controller() {
        let sets = parameter_sets(&controller_description()).unwrap();
        let names: Vec<&str> = sets.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, cases::experiments().controller_names());
        let get = |set: &str, name: &str| {
            sets.iter()
                .find(|s| s.name == set)
                .and_then(|s| s.parameters.iter().find(|(n, _)| n == name))
                .map(|(_, v)| v.clone())
        };
        for set in &sets {
            assert_eq!(get(&set.name, "pitch_ref"), Some(Value::Real(1.0)));
            assert_eq!(get(&set.name, "yaw_ref"), Some(Value::Real(1.0)));
            // no Enumeration parameter (libcosim refuses them): mode travels as mode_number
            assert_eq!(get(&set.name, "mode"), None);
        }
        assert_eq!(get("pi_sfb_pio", "mode_number"), Some(Value::Integer(1)));
        assert_eq!(get("lqr", "mode_number"), Some(Value::Integer(2)));
        assert_eq!(get("claims", "mode_number"), Some(Value::Integer(1)));
        let claims = cases::parameter_set("claims_set.json").unwrap();
        for (name, v) in &claims {
            assert_eq!(get("claims", name), Some(Value::Real(*v)), "{name}");
        }
        let lqr = sets.iter().find(|s| s.name == "lqr").expect("an lqr set");
        let text = ssv(lqr);
        assert!(text.contains("name=\"lqr\""));
        assert!(text.contains("<ssv:Parameter name=\"mode_number\"><ssv:Integer value=\"2\"/>"));
    }

    #[test]
    fn an_enumeration_without_an_integer_twin_is_refused() {
        let mut d = controller_description();
        d.variables.retain(|v| v.name != "mode_number");
        let e = parameter(&d, "mode", &StartValue::Item("lqr".into())).unwrap_err();
        assert!(
            e.to_string().contains("no Integer parameter mode_number"),
            "{e}"
        );
        let d = controller_description();
        assert!(parameter(&d, "V_p", &StartValue::Real(1.0)).is_err());
        assert!(parameter(&d, "nope", &StartValue::Real(1.0)).is_err());
    }
}
