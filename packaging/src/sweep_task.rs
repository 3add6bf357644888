//! `cargo xtask sweep` and `cargo xtask bench`: the Monte Carlo robustness sweep and the
//! benchmarks of the `heli_sweep` crate.
//!
//! The sweep binary links the `fmi` crate (bindgen: libclang), so it is built and run by cargo
//! as a separate package: this crate never depends on it, and `cargo xtask dist` stays free of
//! libclang and Python.
//!
//! - `sweep [args]`: `dist`, then `heli_sweep sweep [args]` (default output folder
//!   `sweep_out/`: samples.csv, summary.md), then the plots from samples.csv with matplotlib in
//!   the project's venv (`python -m heli_cosim.sweep_plots`).
//!   With `--scheduler ADDRESS` (a Dask scheduler, e.g. tcp://host:8786), the runs are sharded
//!   over that cluster by `python -m heli_cosim.dask_run sweep` instead (the same samples.csv and
//!   summary; docs/sweep.md).
//! - `bench [args]`: `dist`, then `cargo bench -p heli_sweep [args]` (criterion), then the fmpy
//!   driver against the Rust master on one 10 s closed loop (`python -m heli_cosim.sweep_bench`).

use std::path::PathBuf;
use std::process::Command;

use anyhow::{Result, bail};

use crate::system::{self, Need};
use crate::tasks::{self, run};
use crate::{paths, python_env};

/// The value of `--out` in `args`, if given (`--out X` or `--out=X`).
fn out_folder(args: &[String]) -> Option<PathBuf> {
    args.iter()
        .enumerate()
        .find_map(|(i, a)| match a.strip_prefix("--out=") {
            Some(v) => Some(PathBuf::from(v)),
            None if a == "--out" => args.get(i + 1).map(PathBuf::from),
            None => None,
        })
}

/// `args` without `--scheduler X` / `--scheduler=X`, and X.
fn take_scheduler(args: &[String]) -> (Vec<String>, Option<String>) {
    let mut rest = Vec::new();
    let mut scheduler = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if let Some(v) = a.strip_prefix("--scheduler=") {
            scheduler = Some(v.to_string());
        } else if a == "--scheduler" {
            scheduler = it.next().cloned();
        } else {
            rest.push(a.clone());
        }
    }
    (rest, scheduler)
}

/// Does `args` ask for help or the version (which the command answers and then does nothing)?
fn asks_for_help(args: &[String]) -> bool {
    args.iter()
        .any(|a| matches!(a.as_str(), "-h" | "--help" | "-V" | "--version"))
}

pub fn sweep(args: &[String]) -> Result<()> {
    system::ensure(&[Need::Libclang, Need::PythonVenv])?;
    if !asks_for_help(args) {
        tasks::dist()?;
    }
    let root = paths::root();
    let (args, scheduler) = take_scheduler(args);
    let args = &args[..];
    let out = out_folder(args).unwrap_or_else(|| root.join("sweep_out"));
    let mut cmd = match &scheduler {
        None => {
            let mut cmd = Command::new(paths::cargo());
            cmd.current_dir(&root)
                .args(["run", "--release", "-p", "heli_sweep", "--", "--dist"])
                .arg(paths::dist())
                .arg("sweep")
                .args(args);
            cmd
        }
        Some(address) => {
            run(
                Command::new(paths::cargo()).current_dir(&root).args([
                    "build",
                    "--release",
                    "-p",
                    "heli_sweep",
                    "--bin",
                    "heli_sweep",
                ]),
                "cargo build -p heli_sweep",
            )?;
            let mut cmd = python_env::module("heli_cosim.dask_run")?;
            cmd.args(["sweep", "--scheduler", address, "--binary"])
                .arg(paths::target_dir().join("release").join("heli_sweep"))
                .arg("--dist")
                .arg(paths::dist())
                .args(args);
            cmd
        }
    };
    if out_folder(args).is_none() {
        cmd.arg("--out").arg(&out);
    }
    let what = match scheduler {
        None => "heli_sweep sweep",
        Some(_) => "python -m heli_cosim.dask_run sweep",
    };
    run(&mut cmd, what)?;
    if asks_for_help(args) {
        return Ok(());
    }
    let samples = out.join("samples.csv");
    if !samples.is_file() {
        bail!("{} was not written", samples.display());
    }
    run(
        python_env::module("heli_cosim.sweep_plots")?
            .arg(&samples)
            .arg("--out")
            .arg(&out)
            // The units and nominal values of the plant that ran.
            .arg("--plant-fmu")
            .arg(paths::dist().join("heli_plant.fmu")),
        "python -m heli_cosim.sweep_plots",
    )
}

pub fn bench(args: &[String]) -> Result<()> {
    system::ensure(&[Need::Libclang, Need::PythonVenv])?;
    tasks::dist()?;
    let root = paths::root();
    run(
        Command::new(paths::cargo())
            .current_dir(&root)
            .args(["bench", "-p", "heli_sweep"])
            .args(args),
        "cargo bench -p heli_sweep",
    )?;
    run(
        python_env::module("heli_cosim.sweep_bench")?
            .arg("--dist")
            .arg(paths::dist()),
        "python -m heli_cosim.sweep_bench",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_output_folder() {
        let args = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(
            out_folder(&args(&["--samples", "5", "--out", "x"])),
            Some("x".into())
        );
        assert_eq!(out_folder(&args(&["--out=y/z"])), Some("y/z".into()));
        assert_eq!(out_folder(&args(&["--samples", "5"])), None);
    }

    #[test]
    fn takes_the_scheduler_out() {
        let args = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(
            take_scheduler(&args(&["--samples", "5", "--scheduler", "tcp://h:8786"])),
            (args(&["--samples", "5"]), Some("tcp://h:8786".into()))
        );
        assert_eq!(
            take_scheduler(&args(&["--scheduler=tcp://h:1", "--seed", "2"])),
            (args(&["--seed", "2"]), Some("tcp://h:1".into()))
        );
        assert_eq!(take_scheduler(&args(&["--seed", "2"])).1, None);
    }
}
