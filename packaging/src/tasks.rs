//! The tasks behind `cargo xtask <task>`.

use std::path::PathBuf;
use std::process::Command;

use anyhow::{Context, Result, bail};

use crate::system::{self, Need};
use crate::{cargo_build, docs, fmu_archive, icon, paths, python_env, ssp};

/// Build each model's library and package one FMU per model description.
pub fn dist() -> Result<Vec<PathBuf>> {
    let mut descriptions: Vec<PathBuf> = std::fs::read_dir(paths::model_descriptions())?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .collect();
    descriptions.sort();
    let models = descriptions
        .iter()
        .map(|path| {
            let xml = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            let description = model_description::parse(&xml)
                .with_context(|| format!("reading {}", path.display()))?;
            Ok((xml, description))
        })
        .collect::<Result<Vec<_>>>()?;
    let ids: Vec<String> = models
        .iter()
        .map(|(_, d)| d.model_identifier.clone())
        .collect();
    let libraries = cargo_build::build_fmu_libraries(&ids)?;
    let (platform, suffix) = cargo_build::platform()?;
    let fmi3_platform = cargo_build::fmi3_platform()?;
    std::fs::create_dir_all(paths::dist())?;
    let mut written = Vec::new();
    for ((xml, description), library_path) in models.iter().zip(&libraries) {
        let library = std::fs::read(library_path)
            .with_context(|| format!("reading {}", library_path.display()))?;
        let id = &description.model_identifier;
        let fragment_path = paths::root()
            .join("packaging/doc")
            .join(format!("{id}.html"));
        let fragment = std::fs::read_to_string(&fragment_path).unwrap_or_default();
        let html = docs::index_html(description, &fragment);
        // The icon, from packaging/icons/<id>.svg when there is one.
        let icon_path = paths::root()
            .join("packaging/icons")
            .join(format!("{id}.svg"));
        let icon = match std::fs::read_to_string(&icon_path) {
            Ok(svg) => Some((
                icon::render(&svg).with_context(|| format!("rendering {}", icon_path.display()))?,
                svg,
            )),
            Err(_) => None,
        };
        let out = paths::dist().join(format!("{id}.fmu"));
        fmu_archive::write(
            &out,
            &fmu_archive::FmuContents {
                model_identifier: id,
                model_description: xml.as_bytes(),
                library: &library,
                platform,
                library_suffix: suffix,
                documentation_html: &html,
                icons: &icon
                    .iter()
                    .map(|(png, _)| ("model.png", png.as_slice()))
                    .collect::<Vec<_>>(),
            },
        )?;
        eprintln!("xtask: wrote {}", out.display());
        written.push(out);
        // The FMI 3.0 FMU: the same library (it exports the fmi3 functions too), the FMI 3.0
        // description generated from this FMI 2.0 text (start values included).
        let fmi3_xml = model_description::fmi3::from_fmi2(xml)
            .with_context(|| format!("writing the FMI 3.0 description of {id}"))?;
        let fmi3_dir = paths::dist().join("fmi3");
        std::fs::create_dir_all(&fmi3_dir)?;
        let out = fmi3_dir.join(format!("{id}.fmu"));
        fmu_archive::write(
            &out,
            &fmu_archive::FmuContents {
                model_identifier: id,
                model_description: fmi3_xml.as_bytes(),
                library: &library,
                platform: fmi3_platform,
                library_suffix: suffix,
                documentation_html: &html,
                icons: &icon
                    .iter()
                    .flat_map(|(png, svg)| {
                        [
                            ("terminalsAndIcons/icon.png", png.as_slice()),
                            ("terminalsAndIcons/icon.svg", svg.as_bytes()),
                        ]
                    })
                    .collect::<Vec<_>>(),
            },
        )?;
        eprintln!("xtask: wrote {}", out.display());
        written.push(out);
    }
    for ssp in ssp::write_dist()? {
        eprintln!("xtask: wrote {}", ssp.display());
    }
    Ok(written)
}

/// Runs `cmd` to its end; an error naming `what` if it cannot start or fails.
pub fn run(cmd: &mut Command, what: &str) -> Result<()> {
    let status = cmd.status().with_context(|| format!("starting {what}"))?;
    if !status.success() {
        bail!("{what} failed ({status})");
    }
    Ok(())
}

/// Every test: Rust (unit, integration through the fmi crate) and Python (fmpy, scipy oracles).
/// Extra arguments go to `cargo test`.
pub fn test(cargo_args: &[String]) -> Result<()> {
    system::ensure(&[
        Need::Libclang,
        Need::Valgrind,
        Need::PythonVenv,
        Need::Libtbb,
    ])?;
    dist()?;
    run(
        Command::new(paths::cargo())
            .current_dir(paths::root())
            .args(["test", "--workspace", "--release"])
            .args(cargo_args),
        "cargo test",
    )?;
    run(
        python_env::module("pytest")?.args(["python/tests", "-q"]),
        "pytest",
    )?;
    memcheck()?;
    eprintln!("xtask: all tests passed");
    Ok(())
}

/// The valgrind memcheck of both FMUs (tests/valgrind/run.sh): zero invalid accesses and zero
/// definitely-lost bytes over 1,000 instance life cycles and the whole FMI 2.0 and FMI 3.0
/// conformance suites (tests/conformance, tests/conformance_fmi3).
fn memcheck() -> Result<()> {
    run(
        Command::new("bash")
            .current_dir(paths::root())
            .arg("tests/valgrind/run.sh"),
        "valgrind memcheck",
    )
}
