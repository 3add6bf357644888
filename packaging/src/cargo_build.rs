//! Builds the FMUs' shared libraries with cargo: one `cdylib` package per model, named after
//! its model identifier (`fmus/<id>/`, library `lib<id>.so`).

use std::path::PathBuf;
use std::process::Command;

use anyhow::{Context, Result, bail};

use crate::paths;

/// FMI 2.0 platform folder and shared-library suffix of the machine we run on.
pub fn platform() -> Result<(&'static str, &'static str)> {
    Ok(match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => ("linux64", "so"),
        ("linux", "x86") => ("linux32", "so"),
        ("macos", "x86_64") | ("macos", "aarch64") => ("darwin64", "dylib"),
        ("windows", "x86_64") => ("win64", "dll"),
        ("windows", "x86") => ("win32", "dll"),
        (os, arch) => bail!("no FMI 2.0 platform folder for {os}/{arch}"),
    })
}

/// FMI 3.0 platform tuple (`<arch>-<sys>`, section 2.5.1.4 of FMI 3.0) of the machine we run on.
pub fn fmi3_platform() -> Result<&'static str> {
    Ok(match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => "x86_64-linux",
        ("linux", "x86") => "x86-linux",
        ("linux", "aarch64") => "aarch64-linux",
        ("macos", "x86_64") => "x86_64-darwin",
        ("macos", "aarch64") => "aarch64-darwin",
        ("windows", "x86_64") => "x86_64-windows",
        ("windows", "x86") => "x86-windows",
        (os, arch) => bail!("no FMI 3.0 platform tuple for {os}/{arch}"),
    })
}

/// The cargo profile of the shipped libraries (`[profile.fmu]` of the workspace's Cargo.toml:
/// the release profile with whole-program LTO, which only these two libraries get because it
/// would slow every test binary's link as much).
pub const FMU_PROFILE: &str = "fmu";

/// `cargo build --profile fmu -p <id> ...` for every model identifier; returns the path of each
/// built library, in the order given.
pub fn build_fmu_libraries(model_identifiers: &[String]) -> Result<Vec<PathBuf>> {
    let mut cmd = Command::new(paths::cargo());
    cmd.current_dir(paths::root())
        .args(["build", "--profile", FMU_PROFILE]);
    for id in model_identifiers {
        cmd.args(["--package", id]);
    }
    let status = cmd.status().context("running cargo build")?;
    if !status.success() {
        bail!("cargo build of the FMU libraries failed ({status})");
    }
    let (_, suffix) = platform()?;
    model_identifiers
        .iter()
        .map(|id| {
            let name = match std::env::consts::OS {
                "windows" => format!("{id}.{suffix}"),
                _ => format!("lib{id}.{suffix}"),
            };
            let lib = paths::target_dir().join(FMU_PROFILE).join(name);
            if !lib.is_file() {
                bail!("cargo build succeeded but {} is missing", lib.display());
            }
            Ok(lib)
        })
        .collect()
}
