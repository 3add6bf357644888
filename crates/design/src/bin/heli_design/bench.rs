//! `heli_design --bench` (`cargo xtask design --bench`): the evaluation rate of the robustness tuning in Rust and in
//! Python. Both run one Nelder-Mead run (fminsearch defaults: 4800 evaluations at most, TolX =
//! TolFun = 1e-4, fminsearch's initial simplex) from the same starting gains on the same
//! objective (||T_wu||_inf with the pole penalty): Rust with this crate's Nelder-Mead and
//! Bruinsma-Steinbuch H-infinity norm (warm-started, stopping early where Nelder-Mead only
//! compares; see `heli_design::tuning::Evaluator`), Python (`heli_cosim.design_oracle bench`)
//! with scipy's Nelder-Mead and slycot's `ab13dd`. The runs take different paths (see
//! docs/design.md, "Why Rust and scipy end at different J"), so the figure compared is
//! evaluations per second; the Python runs first, then the Rust, in the same process tree.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use heli_design::nelder_mead::{Options, minimise_bounded};
use heli_design::tuning::{TuningProblem, initial_guess};
use heli_models::params::HeliParams;

/// The project root, where the Python package lives (`python/`).
const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// CPU seconds used by this process (all threads), from the kernel's accounting.
fn cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    if rc != 0 {
        return f64::NAN;
    }
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

pub fn run(python: Option<PathBuf>) -> Result<()> {
    let root = PathBuf::from(ROOT);
    let python = match python {
        Some(p) => p,
        None => {
            let venv = root.join(".venv/bin/python");
            if !venv.is_file() {
                bail!(
                    "--bench needs a Python with scipy and slycot: give --python PATH, or run \
                     `cargo xtask design --bench`, which sets up the project's .venv"
                );
            }
            venv
        }
    };
    let problem = TuningProblem::new(&HeliParams::PAPER);
    let x0 = initial_guess(&problem)?.to_vector();
    let opts = Options::fminsearch(x0.len());
    let x0_text: Vec<String> = x0.iter().map(|v| format!("{v:?}")).collect();
    let out = Command::new(&python)
        .current_dir(&root)
        .env("PYTHONPATH", root.join("python"))
        .args(["-m", "heli_cosim.design_oracle", "bench", "--x0"])
        .arg(x0_text.join(","))
        .output()
        .with_context(|| format!("running {}", python.display()))?;
    if !out.status.success() {
        bail!(
            "the Python benchmark failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let text = String::from_utf8(out.stdout)?;
    // The last line: "evaluations N seconds S J value".
    let fields: Vec<&str> = text
        .lines()
        .last()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let (Some(evals), Some(secs), Some(j), Some(py_cpu)) =
        (fields.get(1), fields.get(3), fields.get(5), fields.get(7))
    else {
        bail!("unexpected output of the Python benchmark: {text:?}");
    };
    let (evals, secs, py_cpu): (f64, f64, f64) = (evals.parse()?, secs.parse()?, py_cpu.parse()?);
    let py_rate = evals / secs;
    let py_cpu_rate = evals / py_cpu;
    // The Rust run is short: repeat it (the same deterministic search) for at least a second
    // and take the mean rate (the Python figure is one run).
    let mut total = 0.0;
    let mut total_cpu = 0.0;
    let mut repetitions = 0;
    let (mut r, mut work) = (None, (0, 0, 0, 0));
    while total < 1.0 || repetitions < 3 {
        let mut ev = problem.evaluator();
        let (t0, c0) = (Instant::now(), cpu_seconds());
        let m = minimise_bounded(|v, bound| ev.value(v, bound), &x0, &opts);
        let s = t0.elapsed().as_secs_f64();
        total_cpu += cpu_seconds() - c0;
        total += s;
        repetitions += 1;
        let (gains, hamiltonians) = ev.work();
        work = (ev.full, ev.stopped_early, gains, hamiltonians);
        r = Some(m);
    }
    let r = r.expect("at least one repetition");
    let rust_s = total / repetitions as f64;
    let rust_rate = r.evaluations as f64 / rust_s;
    let rust_cpu_rate = r.evaluations as f64 / (total_cpu / repetitions as f64);
    println!(
        "rust:   {} evaluations in {rust_s:.3} s = {rust_rate:.0} evaluations/s (J = {:.6}; mean of {repetitions} runs)",
        r.evaluations, r.value
    );
    println!(
        "        {} norms computed, {} stopped early at the Nelder-Mead bound, the rest penalised; {} gains, {} Hamiltonian eigenvalue problems",
        work.0, work.1, work.2, work.3
    );
    println!(
        "python: {evals} evaluations in {secs:.3} s = {py_rate:.0} evaluations/s (J = {j}; scipy Nelder-Mead + slycot ab13dd)"
    );
    println!(
        "ratio rust / python: {:.1} (wall time); {:.1} (CPU time: rust {rust_cpu_rate:.0}, python {py_cpu_rate:.0} evaluations per CPU second)",
        rust_rate / py_rate,
        rust_cpu_rate / py_cpu_rate
    );
    println!("(command: cargo xtask design --bench{})", {
        let p = python.display().to_string();
        if p.ends_with(".venv/bin/python") {
            String::new()
        } else {
            format!(" --python {p}")
        }
    });
    Ok(())
}
