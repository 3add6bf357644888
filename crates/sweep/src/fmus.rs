//! The two FMUs as a host sees them: loaded through the `fmi` crate's importer, each with its
//! packaged `modelDescription.xml` read by the project's reader (`model_description`), so that
//! the master looks every variable up by name in the FMU itself and never hard-codes a value
//! reference or an Enumeration value.

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use fmi::fmi2::import::Fmi2Import;
use fmi::traits::FmiImport;
use heli_models::cases::{StartValue, StartValues};
use heli_models::params::{HeliParams, UNCERTAIN};
use model_description::{Kind, ModelDescription, Variable};

/// Where the packaged FMUs are (`cargo xtask dist` writes them to `dist/`).
#[derive(Debug, Clone)]
pub struct FmuPaths {
    pub plant: PathBuf,
    pub controller: PathBuf,
}

impl FmuPaths {
    /// `<dir>/heli_plant.fmu` and `<dir>/heli_controller.fmu`, checked to exist.
    pub fn in_dir(dir: &Path) -> Result<FmuPaths> {
        let paths = FmuPaths {
            plant: dir.join("heli_plant.fmu"),
            controller: dir.join("heli_controller.fmu"),
        };
        for p in [&paths.plant, &paths.controller] {
            if !p.is_file() {
                bail!("{} is missing: run `cargo xtask dist` first", p.display());
            }
        }
        Ok(paths)
    }

    /// The FMUs in the `dist/` directory of the source tree this crate was compiled in, where
    /// `cargo xtask dist` writes them: for the tests and benchmarks of this crate, never for
    /// the `heli_sweep` program (which takes `--dist`).
    pub fn of_source_tree() -> Result<FmuPaths> {
        let dist = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../dist");
        FmuPaths::in_dir(&dist)
    }
}

/// One unzipped FMU and its model description.
pub struct Fmu {
    pub import: Fmi2Import,
    pub description: ModelDescription,
}

/// Start values grouped by the FMI function that sets them.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct TypedValues {
    pub real: (Vec<u32>, Vec<f64>),
    pub integer: (Vec<u32>, Vec<i32>),
    pub boolean: (Vec<u32>, Vec<i32>),
}

/// The model description packaged in the FMU at `path`, read from the archive alone (nothing
/// unpacked: for what needs no binary, such as the nominal parameters of a sweep's report).
pub fn read_description(path: &Path) -> Result<ModelDescription> {
    let file = File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut archive = zip::ZipArchive::new(BufReader::new(file))
        .with_context(|| format!("{} is not a zip archive", path.display()))?;
    let mut xml = String::new();
    archive
        .by_name("modelDescription.xml")
        .with_context(|| format!("{} has no modelDescription.xml", path.display()))?
        .read_to_string(&mut xml)
        .with_context(|| format!("reading modelDescription.xml of {}", path.display()))?;
    model_description::parse(&xml).map_err(|e| anyhow!("{}: {e}", path.display()))
}

/// The plant's nominal physical parameters (in the order of `HeliParams::NAMES`): the start
/// values of the plant FMU's model description.
pub fn nominal_of(plant: &ModelDescription) -> Result<[f64; UNCERTAIN]> {
    let mut nominal = [0.0; UNCERTAIN];
    for (slot, name) in nominal.iter_mut().zip(HeliParams::NAMES) {
        *slot = real_start(plant, name)?;
    }
    Ok(nominal)
}

/// [`nominal_of`] the plant FMU at `path`, without unpacking it.
pub fn nominal_parameters(path: &Path) -> Result<[f64; UNCERTAIN]> {
    nominal_of(&read_description(path)?)
}

fn variable<'a>(description: &'a ModelDescription, name: &str) -> Result<&'a Variable> {
    description
        .variable(name)
        .ok_or_else(|| anyhow!("{} has no variable {name:?}", description.model_identifier))
}

/// The start value of the Real variable `name` (a parameter's default).
fn real_start(description: &ModelDescription, name: &str) -> Result<f64> {
    let v = variable(description, name)?;
    if v.kind != Kind::Real {
        bail!("{name} is not a Real variable");
    }
    v.start
        .as_deref()
        .with_context(|| format!("{name} has no start value"))?
        .trim()
        .parse()
        .with_context(|| format!("{name}: bad start value"))
}

impl Fmu {
    /// Unzips `path` to its own temporary directory (every call makes a separate copy of the
    /// shared library, so each worker thread loads its own) and reads its model description.
    pub fn load(path: &Path) -> Result<Fmu> {
        let import = fmi::import::from_path::<Fmi2Import>(path)
            .map_err(|e| anyhow!("the fmi crate cannot import {}: {e}", path.display()))?;
        let xml_path = import.archive_path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&xml_path)
            .with_context(|| format!("reading {}", xml_path.display()))?;
        let description =
            model_description::parse(&xml).map_err(|e| anyhow!("{}: {e}", path.display()))?;
        Ok(Fmu {
            import,
            description,
        })
    }

    pub fn variable(&self, name: &str) -> Result<&Variable> {
        variable(&self.description, name)
    }

    /// Value reference of the variable `name`.
    pub fn vr(&self, name: &str) -> Result<u32> {
        Ok(self.variable(name)?.value_reference)
    }

    /// Value references of several variables, in the order given.
    pub fn vrs<const N: usize>(&self, names: [&str; N]) -> Result<[u32; N]> {
        let mut out = [0; N];
        for (slot, name) in out.iter_mut().zip(names) {
            *slot = self.vr(name)?;
        }
        Ok(out)
    }

    /// `values` as the value references and values of each setter, checked against the types
    /// of the model description (an Enumeration item by name becomes its value).
    pub fn typed(&self, values: &StartValues) -> Result<TypedValues> {
        let mut out = TypedValues::default();
        for (name, value) in values {
            let v = self.variable(name)?;
            let vr = v.value_reference;
            match (v.kind, value) {
                (Kind::Real, StartValue::Real(x)) => {
                    out.real.0.push(vr);
                    out.real.1.push(*x);
                }
                (Kind::Boolean, StartValue::Boolean(b)) => {
                    out.boolean.0.push(vr);
                    out.boolean.1.push(i32::from(*b));
                }
                (Kind::Enumeration, StartValue::Item(item)) => {
                    let items = v
                        .declared_type
                        .as_deref()
                        .and_then(|t| self.description.enum_type(t))
                        .map(|t| t.items.as_slice())
                        .unwrap_or_default();
                    let (_, value) = items.iter().find(|(n, _)| n == item).ok_or_else(|| {
                        anyhow!(
                            "{item:?} is not an item of {name} in {}",
                            self.description.model_identifier
                        )
                    })?;
                    out.integer.0.push(vr);
                    out.integer.1.push(*value);
                }
                (kind, value) => bail!("{name} is a {}, not {value:?}", kind.as_str()),
            }
        }
        Ok(out)
    }
}
