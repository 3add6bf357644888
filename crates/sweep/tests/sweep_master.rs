//! The sweep machinery through the real FMUs (`dist/`, written by `cargo xtask dist`):
//! instance reuse through fmi2Reset, independence of the results from the number of workers,
//! interruption (in the library, and Ctrl-C of the binary), and divergence detection. Runs are short (0.5 to 2 s) to keep CI quick.

use std::io::Read;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use heli_models::cases::experiments;
use heli_models::experiment::{Experiment, Flow, Record, Sample};
use heli_sweep::closed_loop::{self, End};
use heli_sweep::fmus::FmuPaths;
use heli_sweep::master::Master;
use heli_sweep::output::{read_samples, write_samples};
use heli_sweep::sampling;
use heli_sweep::summary::{markdown, summarize};
use heli_sweep::sweep::{self, SampleResult, SweepConfig, Units};

fn paths() -> FmuPaths {
    FmuPaths::of_source_tree().expect("the FMUs: run `cargo xtask dist` (or `cargo xtask test`)")
}

fn experiment(master: &Master, controller: &str, case: &str, scale: f64) -> Experiment {
    let mut exp = Experiment::named(case, "nonlinear", controller).unwrap();
    exp.parameters = master.nominal_parameters().map(|p| p * scale);
    exp.t_stop = 2.0;
    exp
}

fn record(master: &mut Master, exp: &Experiment) -> Vec<Sample> {
    let mut rows = Vec::new();
    master
        .run(exp, |s| {
            rows.push(*s);
            Flow::Continue
        })
        .unwrap();
    rows
}

/// A master reused through fmi2Reset gives bit-identical runs to a freshly instantiated one,
/// whatever ran on it before (another controller mode, other plant parameters).
#[test]
fn reset_instances_equal_fresh_instances() {
    let mut reused = Master::new(&paths(), "reused").unwrap();
    let pi = experiment(&reused, "pi_sfb_pio", "disturbance", 1.2);
    let lqr = experiment(&reused, "lqr", "nominal", 0.8);
    let first_pi = record(&mut reused, &pi);
    let first_lqr = record(&mut reused, &lqr);
    let again_pi = record(&mut reused, &pi);
    let mut fresh = Master::new(&paths(), "fresh").unwrap();
    let fresh_lqr = record(&mut fresh, &lqr);
    assert_eq!(first_pi.len(), 2001);
    assert_eq!(first_pi, again_pi);
    assert_eq!(first_lqr, fresh_lqr);
    // Not vacuous: the runs differ from each other and move.
    assert_ne!(first_pi[2000].y, first_lqr[2000].y);
    assert!(first_pi[2000].y[0] > 0.5);
}

/// Results compared through their Debug text: bit-identical numbers, NaN equal to NaN (a rise
/// time of a 0.5 s run that never reaches 90 % is NaN).
fn same(a: &[SampleResult], b: &[SampleResult]) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

fn config(workers: usize, samples: u64) -> SweepConfig {
    SweepConfig {
        units: Units::Fmus(paths()),
        first: 0,
        samples,
        spread: 0.2,
        seed: 11,
        controllers: vec![
            experiments().controller("pi_sfb_pio").unwrap(),
            experiments().controller("lqr").unwrap(),
        ],
        case: experiments().case("nominal").unwrap(),
        plant: experiments().plant("nonlinear").unwrap(),
        t_stop: 0.5,
        step: 1e-3,
        workers,
    }
}

/// Sample i's parameters and results do not depend on the number of workers; its parameters
/// are the ones the sampler draws for (seed, i).
#[test]
fn results_do_not_depend_on_the_number_of_workers() {
    let stop = AtomicBool::new(false);
    let one = sweep::run(&config(1, 6), &stop, |_| {}).unwrap();
    let two = sweep::run(&config(2, 6), &stop, |_| {}).unwrap();
    assert!(!one.interrupted && !two.interrupted);
    assert_eq!(one.results.len(), 12);
    assert!(same(&one.results, &two.results));
    let nominal = Master::new(&paths(), "nominal")
        .unwrap()
        .nominal_parameters();
    for r in &one.results {
        assert_eq!(r.parameters, sampling::draw(11, r.index, &nominal, 0.2));
        assert!(r.end.is_stable());
    }
}

/// The FMI layer changes no bit: the sweep through the FMUs gives the same results, number for
/// number, as the same sweep on the models linked into this test and called directly
/// (`Units::InProcess`, the floor of the benchmarks), over both controllers, the linear plant
/// and the disturbance case. The nominal parameters read from the plant FMU's archive are the
/// imported FMU's and the model's own.
#[test]
fn the_fmus_and_the_models_in_process_give_the_same_results() {
    let stop = AtomicBool::new(false);
    let nominal = Master::new(&paths(), "nominal")
        .unwrap()
        .nominal_parameters();
    assert_eq!(Units::Fmus(paths()).nominal_parameters().unwrap(), nominal);
    assert_eq!(Units::InProcess.nominal_parameters().unwrap(), nominal);
    for (case, plant) in [("nominal", "nonlinear"), ("disturbance", "linear")] {
        let fmus = SweepConfig {
            case: experiments().case(case).unwrap(),
            plant: experiments().plant(plant).unwrap(),
            t_stop: 4.0,
            ..config(2, 3)
        };
        let in_process = SweepConfig {
            units: Units::InProcess,
            ..fmus.clone()
        };
        let through_fmus = sweep::run(&fmus, &stop, |_| {}).unwrap();
        let direct = sweep::run(&in_process, &stop, |_| {}).unwrap();
        assert_eq!(through_fmus.results.len(), 6);
        assert!(
            same(&through_fmus.results, &direct.results),
            "{case} on the {plant} plant"
        );
        // Not vacuous: every run completed with metrics, and the samples differ.
        assert!(direct.results.iter().all(|r| r.metrics.is_some()));
        assert_ne!(
            format!("{:?}", direct.results[0].metrics),
            format!("{:?}", direct.results[2].metrics)
        );
    }
}

/// `heli_sweep sweep --in-process` writes the samples.csv of the FMU sweep byte for byte, and the
/// same summary.md but for the line with the wall time; `--in-process` with `--results` is
/// refused.
#[test]
fn the_in_process_command_writes_the_files_of_the_fmu_sweep() {
    let dist = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../dist");
    let sweep = |extra: &[&str]| {
        let out = tempfile::tempdir().unwrap();
        let status = Command::new(env!("CARGO_BIN_EXE_heli_sweep"))
            .arg("--dist")
            .arg(&dist)
            .args(["sweep", "--samples", "3", "--seed", "5", "--t-stop", "1"])
            .args(["--controllers", "pi_sfb_pio,claims", "--out"])
            .arg(out.path())
            .args(extra)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .unwrap();
        assert!(status.success(), "heli_sweep sweep {extra:?}: {status}");
        let read = |name: &str| std::fs::read_to_string(out.path().join(name)).unwrap();
        let summary: Vec<String> = read("summary.md")
            .lines()
            .filter(|l| !l.contains("wall time"))
            .map(str::to_owned)
            .collect();
        (read("samples.csv"), summary)
    };
    let (fmu_rows, fmu_summary) = sweep(&[]);
    let (rows, summary) = sweep(&["--in-process"]);
    assert_eq!(fmu_rows.lines().count(), 7);
    assert_eq!(rows, fmu_rows);
    assert_eq!(summary, fmu_summary);
    let refused = Command::new(env!("CARGO_BIN_EXE_heli_sweep"))
        .args(["sweep", "--in-process", "--results", "rows.csv"])
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(
        String::from_utf8_lossy(&refused.stderr).contains("cannot be used with"),
        "{}",
        String::from_utf8_lossy(&refused.stderr)
    );
}

/// Shards (`--first`) run exactly the samples of the full sweep: their rows, concatenated in
/// sample order, are the full sweep's samples.csv byte for byte. The rows read back (as a
/// cluster run gathers them) give the same file and the same summary, and rows missing, twice,
/// or of another seed are refused.
#[test]
fn shards_write_the_rows_of_the_full_sweep() {
    let stop = AtomicBool::new(false);
    let full = sweep::run(&config(2, 7), &stop, |_| {}).unwrap();
    let mut gathered = Vec::new();
    for (first, samples) in [(0, 3), (3, 1), (4, 3)] {
        let shard = SweepConfig {
            first,
            ..config(1, samples)
        };
        let part = sweep::run(&shard, &stop, |_| {}).unwrap();
        assert_eq!(part.results.len() as u64, 2 * samples);
        assert!(
            part.results
                .iter()
                .all(|r| (first..first + samples).contains(&r.index))
        );
        gathered.extend(part.results);
    }
    assert!(same(&full.results, &gathered));
    let dir = tempfile::tempdir().unwrap();
    let csv = |name: &str, results: &[SampleResult]| {
        let path = dir.path().join(name);
        write_samples(&path, results, 0.5).unwrap();
        (std::fs::read(&path).unwrap(), path)
    };
    let (full_csv, full_path) = csv("full.csv", &full.results);
    let (shards_csv, _) = csv("shards.csv", &gathered);
    assert_eq!(full_csv, shards_csv);

    let nominal = Master::new(&paths(), "nominal")
        .unwrap()
        .nominal_parameters();
    let back =
        sweep::from_rows(&config(2, 7), read_samples(&full_path).unwrap(), &nominal).unwrap();
    assert_eq!(csv("back.csv", &back.results).0, full_csv);
    let report = |results: &[SampleResult]| {
        let s: Vec<_> = config(2, 7)
            .controllers
            .iter()
            .map(|&c| summarize(results, c))
            .collect();
        markdown(&s, &nominal, "")
    };
    assert_eq!(report(&back.results), report(&full.results));

    let refused = |results: Vec<SampleResult>, cfg: SweepConfig| {
        sweep::from_rows(&cfg, results, &nominal)
            .unwrap_err()
            .to_string()
    };
    let mut twice = full.results.clone();
    twice.push(full.results[5].clone());
    assert!(refused(twice, config(2, 7)).contains("twice"));
    let mut missing = full.results.clone();
    missing.remove(5);
    let msg = refused(missing, config(2, 7));
    assert!(msg.contains("no run of sample 2 with lqr"), "{msg}");
    let other_seed = SweepConfig {
        seed: 12,
        ..config(2, 7)
    };
    assert!(refused(full.results.clone(), other_seed).contains("seed 12"));
}

/// A shard streams its rows as they come, like a sweep from 0: on one worker, the first row is
/// handed on with the first result (not held until the end), and the rows are its results.
#[test]
fn a_shard_streams_its_rows() {
    let shard = SweepConfig {
        first: 5,
        ..config(1, 3)
    };
    let arrived = std::cell::Cell::new(0);
    let mut at_first_row = None;
    let mut rows = Vec::new();
    let part = sweep::run_streaming(
        &shard,
        &AtomicBool::new(false),
        |_| arrived.set(arrived.get() + 1),
        |r| {
            at_first_row.get_or_insert(arrived.get());
            rows.push(r.clone());
            Ok(())
        },
    )
    .unwrap();
    assert_eq!(at_first_row, Some(1));
    assert_eq!(rows.len(), 6);
    assert!(same(&rows, &part.results));
    assert_eq!(rows[0].index, 5);
}

/// The rows a streaming sweep hands on come in the order of the sorted results (sample index,
/// then the controllers' order in `experiments/cases.toml`, here the reverse of the order they
/// are given in), and are the same as the results of a sweep on one worker, sorted
/// independently here.
#[test]
fn streamed_rows_come_in_row_order() {
    let mut cfg = config(2, 8);
    cfg.controllers.reverse();
    let mut rows = Vec::new();
    let streamed = sweep::run_streaming(
        &cfg,
        &AtomicBool::new(false),
        |_| {},
        |r| {
            rows.push(r.clone());
            Ok(())
        },
    )
    .unwrap();
    let mut one = sweep::run(&config(1, 8), &AtomicBool::new(false), |_| {}).unwrap();
    let position = |name: &str| {
        experiments()
            .controllers
            .iter()
            .position(|c| c.name == name)
            .unwrap()
    };
    one.results
        .sort_by_key(|r| (r.index, position(&r.controller.name)));
    assert_eq!(rows.len(), 16);
    assert!(same(&rows, &streamed.results));
    assert!(same(&rows, &one.results));
    assert_eq!(rows[0].controller.name, "pi_sfb_pio");
}

/// Setting the stop flag (what Ctrl-C does) ends the sweep early with the finished runs, each
/// identical to the same run of an uninterrupted sweep.
#[test]
fn interruption_keeps_the_finished_runs() {
    // The stop flag is raised by the collector while the workers run ahead of it, so the
    // sweep must be long enough that they cannot finish it all before the flag is seen, even
    // on a loaded machine: 20,000 runs of 0.5 s, of which the collector sees 3 before stopping.
    const SAMPLES: u64 = 10_000;
    let full = sweep::run(&config(2, SAMPLES), &AtomicBool::new(false), |_| {}).unwrap();
    let stop = AtomicBool::new(false);
    let mut seen = 0;
    let part = sweep::run(&config(2, SAMPLES), &stop, |_| {
        seen += 1;
        if seen == 3 {
            stop.store(true, Ordering::Relaxed);
        }
    })
    .unwrap();
    assert!(part.interrupted);
    assert!(part.results.len() >= 3 && part.results.len() < full.results.len());
    for r in &part.results {
        let twin = full
            .results
            .iter()
            .find(|f| f.index == r.index && f.controller.name == r.controller.name)
            .unwrap();
        assert!(same(std::slice::from_ref(r), std::slice::from_ref(twin)));
    }
}

/// A pitch motor wired backwards (K_pp < 0) turns the LQR's pitch loop into positive feedback:
/// the run must be reported as diverged (|angle| past the bound) before t_stop, with no metrics.
#[test]
fn a_diverging_loop_is_detected() {
    let mut master = Master::new(&paths(), "diverging").unwrap();
    let mut exp = experiment(&master, "lqr", "nominal", 1.0);
    exp.parameters[0] = -exp.parameters[0];
    exp.t_stop = 10.0;
    let mut rec = Record::default();
    let (end, metrics) = closed_loop::run(&mut master, &exp, &mut rec).unwrap();
    match end {
        End::Diverged { t } => assert!(t < 10.0),
        other => panic!("expected a divergence, got {other:?}"),
    }
    assert!(metrics.is_none());
    let last = rec
        .pitch
        .last()
        .unwrap()
        .abs()
        .max(rec.yaw.last().unwrap().abs());
    assert!(last < closed_loop::DIVERGENCE_BOUND);
    // The master stays usable after a stopped run.
    let nominal = experiment(&master, "lqr", "nominal", 1.0);
    let (end, metrics) = closed_loop::run(&mut master, &nominal, &mut rec).unwrap();
    assert_eq!(end, End::Completed);
    assert!(metrics.is_some());
}

/// Ctrl-C (SIGINT) during `heli_sweep sweep`: the running samples finish, the files hold the
/// finished runs, and the exit status is 130 (the shells' 128 + SIGINT), so that a script sees
/// that the sweep did not complete.
#[test]
fn an_interrupted_sweep_exits_with_130_and_keeps_its_rows() {
    let dist = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../dist");
    let out = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_heli_sweep"))
        .args(["--dist"])
        .arg(&dist)
        .args([
            "sweep",
            "--samples",
            "100000",
            "--seed",
            "3",
            "--workers",
            "1",
            "--out",
        ])
        .arg(out.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the first finished rows, then interrupt.
    let samples = out.path().join("samples.csv");
    let start = Instant::now();
    while std::fs::read_to_string(&samples).map_or(0, |t| t.lines().count()) < 3 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no rows after 120 s"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert_eq!(status.code(), Some(130), "stderr: {stderr}");
    assert!(stderr.contains("interrupted after"), "stderr: {stderr}");
    assert!(
        !stderr.contains("error:"),
        "an interruption is not an error: {stderr}"
    );
    let rows = std::fs::read_to_string(&samples).unwrap().lines().count();
    assert!(rows >= 3, "the finished rows are kept ({rows} lines)");
    assert!(out.path().join("summary.md").exists());
}
