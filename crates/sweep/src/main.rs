//! `heli_sweep`: the Monte Carlo robustness sweep (`sweep`), single closed-loop runs written to
//! CSV (`trajectory`, for comparing this master with the fmpy driver), and the project's
//! step-response metrics of such a CSV file (`metrics`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use clap::{Parser, Subcommand};
use heli_design::robust::{self, PlantOutcomes, WorstCase};
use heli_models::cases::{self, Case, Controller, Plant};
use heli_models::experiment::{Experiment, Flow, Outcome, Record};
use heli_models::metrics::{AxisMetrics, RunMetrics};
use heli_sweep::fmus::FmuPaths;
use heli_sweep::master::Master;
use heli_sweep::output::{
    SamplesWriter, TRAJECTORY_COLUMNS, TrajectoryWriter, read_samples, write_samples,
};
use heli_sweep::robust_check::{self, CheckConfig};
use heli_sweep::summary::{markdown, summarize};
use heli_sweep::sweep::{self, SweepConfig, SweepOutcome, Units};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};

#[derive(Parser)]
#[command(version, about)]
struct Cli {
    /// Folder with heli_plant.fmu and heli_controller.fmu (`cargo xtask dist` writes dist/).
    #[arg(long, default_value = "dist", global = true)]
    dist: PathBuf,
    #[command(subcommand)]
    command: Command,
}

/// The help text of a controller list, naming the controllers of `experiments/cases.toml`.
fn controllers_help() -> String {
    format!(
        "Comma-separated controllers of experiments/cases.toml: {}",
        cases::experiments().controller_names().join(", ")
    )
}

#[derive(Subcommand)]
enum Command {
    /// Monte Carlo sweep over the ten physical plant parameters.
    Sweep {
        /// Number of plants drawn (at least 1).
        #[arg(long, default_value_t = 1000)]
        samples: u64,
        /// Each parameter is uniform in nominal * [1 - spread, 1 + spread], 0 <= spread < 1.
        #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
        spread: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long, default_value = "pi_sfb_pio,paper,claims,lqr", value_delimiter = ',', help = controllers_help())]
        controllers: Vec<String>,
        /// A case of experiments/cases.toml without a parameter scale: nominal (alias step),
        /// disturbance (d = 1 V on both motors for t >= 3 s), hardware_step_saturated.
        #[arg(long, default_value = "nominal")]
        case: String,
        /// nonlinear or linear.
        #[arg(long, default_value = "nonlinear")]
        plant: String,
        /// Worker threads (default: every core).
        #[arg(long)]
        workers: Option<usize>,
        /// Length of each run, s [default: t_stop of experiments/cases.toml].
        #[arg(long)]
        t_stop: Option<f64>,
        /// Communication step, s [default: step of experiments/cases.toml].
        #[arg(long)]
        step: Option<f64>,
        /// Output folder: samples.csv and summary.md.
        #[arg(long, default_value = "sweep_out")]
        out: PathBuf,
        /// Index of the first sample: run samples [first, first + samples) only, each row the
        /// one the sweep from 0 writes (a shard of a larger sweep, see docs/sweep.md).
        #[arg(long, default_value_t = 0)]
        first: u64,
        /// Run nothing: read the runs of this sweep from FILE (a samples.csv, for example the
        /// rows of its shards gathered from a cluster), check that they are every run of it
        /// once, and write samples.csv and summary.md from them.
        #[arg(long, value_name = "FILE")]
        results: Option<PathBuf>,
        /// With --results: the wall time (s) of the runs, for the summary (with --workers, the
        /// number of workers that ran them).
        #[arg(long, value_name = "S", requires = "results")]
        wall_time: Option<f64>,
        /// Run the plant and controller models linked into this program instead of the FMUs
        /// (no FMI layer; the same rows): the floor that the sweep's cost is measured against
        /// (docs/performance.md).
        #[arg(long, conflicts_with = "results")]
        in_process: bool,
    },
    /// One closed-loop run written to CSV, one row per communication point.
    Trajectory {
        /// A controller of experiments/cases.toml: pi_sfb_pio, paper, lqr, claims.
        #[arg(long, default_value = "pi_sfb_pio")]
        controller: String,
        /// A case of experiments/cases.toml (nominal, disturbance, uncertainty_plus20, ...).
        #[arg(long, default_value = "nominal")]
        case: String,
        /// nonlinear or linear.
        #[arg(long, default_value = "nonlinear")]
        plant: String,
        /// Factor on the ten physical plant parameters, instead of the case's.
        #[arg(long)]
        scale: Option<f64>,
        /// Length of the run, s [default: t_stop of experiments/cases.toml].
        #[arg(long)]
        t_stop: Option<f64>,
        /// Communication step, s [default: step of experiments/cases.toml].
        #[arg(long)]
        step: Option<f64>,
        #[arg(long)]
        out: PathBuf,
    },
    /// The robust design's bounds checked on random plants of the box through the FMUs: the
    /// paper's step, the hardware step with the limits on and the paper's disturbance on each
    /// plant; prints the worst case of each bound with its plant.
    RobustCheck {
        /// Number of plants drawn (each parameter uniform in nominal x [1 - spread, 1 + spread],
        /// sample i from stream i of the seed, as the sweep draws them).
        #[arg(long, default_value_t = 10_000)]
        samples: u64,
        #[arg(long, default_value_t = 0.2)]
        spread: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// A controller of experiments/cases.toml.
        #[arg(long, default_value = "pi_sfb_pio")]
        controller: String,
        /// Worker threads (default: every core).
        #[arg(long)]
        workers: Option<usize>,
        /// Also write the report (markdown) to this file.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The step-response metrics of a trajectory CSV (the columns of `trajectory`), as JSON.
    Metrics {
        /// The case whose reference and disturbance window the metrics use.
        #[arg(long, default_value = "nominal")]
        case: String,
        trajectory: PathBuf,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => match e.downcast_ref::<Interrupted>() {
            // The shells' convention for a run ended by SIGINT (128 + 2): a script that runs the
            // sweep sees that it did not finish, although the finished runs were written.
            Some(interrupted) => {
                eprintln!("heli_sweep: {interrupted}");
                ExitCode::from(130)
            }
            None => {
                eprintln!("heli_sweep: error: {e:#}");
                ExitCode::FAILURE
            }
        },
    }
}

/// A sweep stopped by Ctrl-C after `runs` of `total` runs (its files hold the finished ones).
#[derive(Debug)]
struct Interrupted {
    runs: usize,
    total: u64,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "interrupted after {} of {} runs (the files hold the finished ones)",
            self.runs, self.total
        )
    }
}

impl std::error::Error for Interrupted {}

fn lookup<T>(found: std::result::Result<T, String>) -> Result<T> {
    found.map_err(|e| anyhow!(e))
}

/// A case by key; `step`, the sweep's former name of the nominal case, is accepted too.
fn case(key: &str) -> Result<&'static Case> {
    let key = if key == "step" { "nominal" } else { key };
    lookup(cases::experiments().case(key))
}

fn plant(name: &str) -> Result<&'static Plant> {
    lookup(cases::experiments().plant(name))
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::RobustCheck {
            samples,
            spread,
            seed,
            controller,
            workers,
            out,
        } => {
            if samples == 0 {
                bail!("--samples must be at least 1");
            }
            if !(0.0..1.0).contains(&spread) {
                bail!("--spread must be in [0, 1), not {spread}");
            }
            let cfg = CheckConfig {
                fmus: FmuPaths::in_dir(&cli.dist)?,
                samples,
                spread,
                seed,
                controller: lookup(cases::experiments().controller(&controller))?,
                workers: workers.unwrap_or_else(|| {
                    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
                }),
            };
            robust_check_command(&cfg, out.as_deref())
        }
        Command::Metrics {
            case: key,
            trajectory,
        } => {
            let m = trajectory_metrics(&trajectory, case(&key)?)?;
            println!("{}", serde_json::to_string_pretty(&metrics_json(&m))?);
            Ok(())
        }
        Command::Trajectory {
            controller,
            case: key,
            plant: plant_name,
            scale,
            t_stop,
            step,
            out,
        } => {
            let fmus = FmuPaths::in_dir(&cli.dist)?;
            let (case, plant) = (case(&key)?, plant(&plant_name)?);
            if !case.runs_on(&plant.name) {
                bail!("case {} does not run on the {} plant", case.key, plant.name);
            }
            let controller = lookup(cases::experiments().controller(&controller))?;
            let mut master = Master::new(&fmus, "trajectory")?;
            let nominal = master.nominal_parameters();
            let mut exp = Experiment::new(case, plant, controller, nominal);
            if let Some(s) = scale {
                exp.parameters = nominal.map(|p| p * s);
            }
            exp.t_stop = t_stop.unwrap_or(exp.t_stop);
            exp.step = step.unwrap_or(exp.step);
            let mut writer = TrajectoryWriter::create(&out)?;
            let mut write_error = None;
            let outcome = master.run(&exp, |s| match writer.row(s) {
                Ok(()) => Flow::Continue,
                Err(e) => {
                    write_error = Some(e);
                    Flow::Stop
                }
            })?;
            if let Some(e) = write_error {
                return Err(e).with_context(|| format!("writing {}", out.display()));
            }
            writer.finish()?;
            if let Outcome::StepFailed { t, unit } = outcome {
                bail!(
                    "{}: doStep failed at t = {t} s (rows up to t are in {})",
                    unit.model_identifier(),
                    out.display()
                );
            }
            Ok(())
        }
        Command::Sweep {
            samples,
            spread,
            seed,
            controllers,
            case: key,
            plant: plant_name,
            workers,
            t_stop,
            step,
            out,
            first,
            results,
            wall_time,
            in_process,
        } => {
            if samples == 0 {
                bail!("--samples must be at least 1");
            }
            if !(0.0..1.0).contains(&spread) {
                bail!("--spread must be in [0, 1), not {spread}");
            }
            let case = case(&key)?;
            if case.parameter_scale != 1.0 {
                bail!(
                    "case {} scales the plant's parameters; a sweep draws them (use nominal, disturbance or hardware_step_saturated)",
                    case.key
                );
            }
            let plant = plant(&plant_name)?;
            if !case.runs_on(&plant.name) {
                bail!("case {} does not run on the {} plant", case.key, plant.name);
            }
            let workers = workers.unwrap_or_else(|| {
                std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
            });
            // Each controller once, in the order given.
            let mut unique: Vec<&'static Controller> = Vec::new();
            for name in controllers {
                let c = lookup(cases::experiments().controller(name.trim()))?;
                if !unique.iter().any(|u| u.name == c.name) {
                    unique.push(c);
                }
            }
            let cfg = SweepConfig {
                units: if in_process {
                    Units::InProcess
                } else {
                    Units::Fmus(FmuPaths::in_dir(&cli.dist)?)
                },
                first,
                samples,
                spread,
                seed,
                controllers: unique,
                case,
                plant,
                t_stop: t_stop.unwrap_or(cases::experiments().t_stop),
                step: step.unwrap_or(cases::experiments().step),
                workers,
            };
            match results {
                Some(rows) => {
                    let nominal = cfg.units.nominal_parameters()?;
                    let outcome = sweep::from_rows(&cfg, read_samples(&rows)?, &nominal)
                        .with_context(|| format!("{}", rows.display()))?;
                    write_samples(&out.join("samples.csv"), &outcome.results, cfg.t_stop)?;
                    write_report(&cfg, &outcome, wall_time.unwrap_or(f64::NAN), &out)
                }
                None => sweep_command(&cfg, &out),
            }
        }
    }
}

/// Reads a trajectory CSV and computes the metrics of `case` from it.
fn trajectory_metrics(path: &Path, case: &Case) -> Result<RunMetrics> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .with_context(|| format!("{} is empty", path.display()))?
        .split(',')
        .map(str::trim)
        .collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| anyhow!("{} has no column {name}", path.display()))
    };
    let [t, pitch, yaw] = [
        column(TRAJECTORY_COLUMNS[0])?,
        column("plant.pitch")?,
        column("plant.yaw")?,
    ];
    let [v_p, v_y] = [column("controller.V_p")?, column("controller.V_y")?];
    let mut rec = Record::default();
    for (n, line) in lines.enumerate() {
        let fields: Vec<f64> = line
            .split(',')
            .map(|f| f.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .with_context(|| format!("{}: row {} is not numbers", path.display(), n + 2))?;
        if fields.len() != header.len() {
            bail!(
                "{}: row {} has {} fields",
                path.display(),
                n + 2,
                fields.len()
            );
        }
        rec.t.push(fields[t]);
        rec.pitch.push(fields[pitch]);
        rec.yaw.push(fields[yaw]);
        rec.v_p.push(fields[v_p]);
        rec.v_y.push(fields[v_y]);
    }
    let Some(&t_end) = rec.t.last() else {
        bail!("{} has no rows", path.display());
    };
    Ok(RunMetrics::of(&rec, case.reference, case.window(t_end)))
}

fn metrics_json(m: &RunMetrics) -> Value {
    let number = |x: f64| serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number);
    let option = |x: Option<f64>| x.map_or(Value::Null, number);
    let axis = |a: &AxisMetrics| {
        json!({
            "rise_time": option(a.rise_time),
            "settling_time": option(a.settling_time),
            "overshoot_percent": number(a.overshoot_percent),
            "ise": number(a.ise),
            "iae": number(a.iae),
            "window_ise": option(a.window_ise),
            "window_max_error": option(a.window_max_error),
        })
    };
    json!({"pitch": axis(&m.pitch), "yaw": axis(&m.yaw), "peak_v": [number(m.peak_v[0]), number(m.peak_v[1])]})
}

/// The progress bar of a long command: `len` items named `items`.
fn progress_bar(len: u64, items: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {items} ({{per_sec}}, eta {{eta}})"
        ))
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}

fn robust_check_command(cfg: &CheckConfig, out: Option<&Path>) -> Result<()> {
    let stop = AtomicBool::new(false);
    let bar = progress_bar(cfg.samples, "plants");
    let t0 = Instant::now();
    let results = robust_check::run(cfg, &stop, |_| bar.inc(1))?;
    let wall = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let plants: Vec<PlantOutcomes> = results.into_iter().map(|(_, p)| p).collect();
    let worst = WorstCase::of(&plants);
    let violating = |check: &dyn Fn(&WorstCase) -> bool| {
        plants
            .iter()
            .filter(|p| !check(&WorstCase::of(std::slice::from_ref(p))))
            .count()
    };
    let b = robust::BOUNDS;
    let over = violating(&|w| w.failures == 0 && w.worst_overshoot() <= b.overshoot_percent);
    let settle = violating(&|w| w.failures == 0 && w.worst_settling() <= b.settling_time);
    let reject = violating(&|w| w.failures == 0 && w.worst_late_error() <= b.rejection);
    let all = violating(&|w| w.meets(&b));
    let report = format!(
        "## Robust check: controller {} ({}), {} plants (+-{} %, seed {}), {} runs of {} s through the FMUs in {wall:.1} s on {} workers\n\n\
         plants outside a bound: overshoot {over}, settling {settle}, rejection {reject}; any bound {all}\n\n\
         worst case of each bound (parameters as factors on nominal):\n\n```text\n{}```\n\n{}\n",
        cfg.controller.name,
        cfg.controller.title,
        plants.len(),
        100.0 * cfg.spread,
        cfg.seed,
        plants.len() * robust::SCENARIOS.len(),
        cases::experiments().t_stop,
        cfg.workers,
        worst.report(),
        robust::SCENARIOS
            .iter()
            .enumerate()
            .take(2)
            .map(|(k, sc)| format!(
                "- {}: {}",
                sc.name(),
                WorstCase::of_run(&plants, k).step_summary()
            ))
            .collect::<Vec<_>>()
            .join("\n"),
    );
    println!("{report}");
    if let Some(path) = out {
        std::fs::write(path, &report).with_context(|| format!("writing {}", path.display()))?;
        eprintln!("heli_sweep: wrote {}", path.display());
    }
    Ok(())
}

fn sweep_command(cfg: &SweepConfig, out: &Path) -> Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        ctrlc::set_handler(move || {
            // The first Ctrl-C lets the running samples finish; the results so far are written.
            stop.store(true, Ordering::Relaxed);
        })
        .context("installing the Ctrl-C handler")?;
    }
    let bar = progress_bar(cfg.jobs(), "runs");
    let samples_csv = out.join("samples.csv");
    // The rows are written as the runs finish (in row order), not held until the end.
    let mut rows = SamplesWriter::create(&samples_csv, cfg.t_stop)?;
    let t0 = Instant::now();
    let outcome = match sweep::run_streaming(cfg, &stop, |_| bar.inc(1), |r| rows.row(r)) {
        Ok(outcome) => outcome,
        Err(e) => {
            // A failed sweep leaves no samples.csv behind (as when it was written at the end).
            drop(rows);
            let _ = std::fs::remove_file(&samples_csv);
            return Err(e);
        }
    };
    let wall = t0.elapsed().as_secs_f64();
    rows.finish()?;
    bar.finish_and_clear();
    write_report(cfg, &outcome, wall, out)
}

/// Writes summary.md of `outcome` (whose samples.csv is written) into `out`, and prints the
/// summary; `wall` is the wall time of the runs (s).
fn write_report(cfg: &SweepConfig, outcome: &SweepOutcome, wall: f64, out: &Path) -> Result<()> {
    let nominal = cfg.units.nominal_parameters()?;
    let samples_csv = out.join("samples.csv");
    let summaries: Vec<_> = cfg
        .controllers
        .iter()
        .map(|&c| summarize(&outcome.results, c))
        .collect();
    let runs = outcome.results.len();
    // A shard names its samples.
    let samples = match cfg.first {
        0 => format!("{}", cfg.samples),
        first => format!("{} (from {first})", cfg.samples),
    };
    let header = format!(
        "## Monte Carlo sweep: {samples} samples x {} controllers, case {}, spread +-{} %, seed {}, {}, {} s at h = {} s\n\n\
         {runs} closed-loop runs in {wall:.1} s wall time on {} workers: {:.1} runs/s, {:.1} runs/s per worker{}",
        cfg.controllers.len(),
        cfg.case.key,
        100.0 * cfg.spread,
        cfg.seed,
        cfg.plant.title,
        cfg.t_stop,
        cfg.step,
        cfg.workers,
        runs as f64 / wall,
        runs as f64 / wall / cfg.workers as f64,
        if outcome.interrupted {
            " (interrupted: only the finished runs are included)"
        } else {
            ""
        },
    );
    let report = markdown(&summaries, &nominal, &header);
    let summary_md = out.join("summary.md");
    std::fs::write(&summary_md, &report)
        .with_context(|| format!("writing {}", summary_md.display()))?;
    println!("{report}");
    eprintln!(
        "heli_sweep: wrote {} and {}",
        samples_csv.display(),
        summary_md.display()
    );
    if outcome.interrupted {
        return Err(Interrupted {
            runs,
            total: cfg.jobs(),
        }
        .into());
    }
    Ok(())
}
