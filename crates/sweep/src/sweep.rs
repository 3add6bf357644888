//! The Monte Carlo sweep: every sample draws the ten plant parameters (see [`sampling`]) and
//! runs the closed loop once per controller. Work is shared by worker threads that each own one
//! [`Master`] (importers and instances are not `Send`); a worker takes the next (sample,
//! controller) job from a shared counter and sends the result back. Setting `stop` (Ctrl-C)
//! lets every worker finish its current run and quit: the results so far are returned.
//!
//! [`Units::InProcess`] runs the same sweep on the models linked into this program, without
//! the FMI layer: the floor that the FMU sweep's cost is measured against
//! (docs/performance.md). Both write the same rows.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;

use anyhow::{Context, Result, anyhow};
use heli_models::cases::{self, Case, Controller, Plant};
use heli_models::experiment::{Experiment, GridError, InProcess, LoopUnits, Record};
use heli_models::metrics::RunMetrics;
use heli_models::params::UNCERTAIN;

use crate::closed_loop::{self, End};
use crate::fmus::FmuPaths;
use crate::master::Master;
use crate::sampling;

/// The plant's ten physical parameters of one sample (in the order of `HeliParams::NAMES`).
pub type PlantParameters = [f64; UNCERTAIN];

/// What runs the closed loops of a sweep.
#[derive(Debug, Clone)]
pub enum Units {
    /// The packaged FMUs through the `fmi` crate's importer (each worker imports its own
    /// copy): the sweep.
    Fmus(FmuPaths),
    /// The plant and controller models called directly in this process, with no FMI layer
    /// between them and the master: the sweep's floor, for benchmarks.
    InProcess,
}

impl Units {
    /// The plant's nominal physical parameters, which the samples scale: the start values of
    /// the plant FMU's model description, or of the plant model itself in process.
    pub fn nominal_parameters(&self) -> Result<PlantParameters> {
        match self {
            Units::Fmus(paths) => crate::fmus::nominal_parameters(&paths.plant),
            Units::InProcess => Ok(InProcess::default().plant.params().uncertain()),
        }
    }
}

#[derive(Debug, Clone)]
pub struct SweepConfig {
    pub units: Units,
    /// Index of the first sample: the sweep runs samples [first, first + samples), each the
    /// same run as in a sweep from 0 (a shard of a larger sweep).
    pub first: u64,
    pub samples: u64,
    /// Relative half-width of the uniform draws (0.2: +-20 % of nominal).
    pub spread: f64,
    pub seed: u64,
    pub controllers: Vec<&'static Controller>,
    pub case: &'static Case,
    pub plant: &'static Plant,
    pub t_stop: f64,
    pub step: f64,
    pub workers: usize,
}

impl SweepConfig {
    pub fn jobs(&self) -> u64 {
        self.samples * self.controllers.len() as u64
    }
}

/// One (sample, controller) run.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleResult {
    pub index: u64,
    pub controller: &'static Controller,
    pub parameters: PlantParameters,
    pub end: End,
    pub metrics: Option<RunMetrics>,
}

#[derive(Debug)]
pub struct SweepOutcome {
    /// Sorted by sample index, then controller.
    pub results: Vec<SampleResult>,
    /// True if `stop` was set before every job had run.
    pub interrupted: bool,
}

fn worker(
    cfg: &SweepConfig,
    id: usize,
    next_job: &AtomicU64,
    stop: &AtomicBool,
    results: &mpsc::SyncSender<Result<SampleResult>>,
) -> Result<()> {
    match &cfg.units {
        Units::Fmus(paths) => {
            let mut master = Master::new(paths, &format!("sweep{id}"))
                .with_context(|| format!("worker {id}: loading the FMUs"))?;
            let nominal = master.nominal_parameters();
            run_jobs(cfg, &mut master, &nominal, next_job, stop, results)
        }
        Units::InProcess => {
            let nominal = cfg.units.nominal_parameters()?;
            run_jobs(
                cfg,
                &mut InProcess::default(),
                &nominal,
                next_job,
                stop,
                results,
            )
        }
    }
}

/// Takes jobs until there are none left (or `stop`), running each on `units`.
fn run_jobs<U>(
    cfg: &SweepConfig,
    units: &mut U,
    nominal: &PlantParameters,
    next_job: &AtomicU64,
    stop: &AtomicBool,
    results: &mpsc::SyncSender<Result<SampleResult>>,
) -> Result<()>
where
    U: LoopUnits,
    U::Error: From<GridError> + Into<anyhow::Error>,
{
    let mut recorder = Record::default();
    let n_controllers = cfg.controllers.len() as u64;
    while !stop.load(Ordering::Relaxed) {
        let job = next_job.fetch_add(1, Ordering::Relaxed);
        if job >= cfg.jobs() {
            break;
        }
        let index = cfg.first + job / n_controllers;
        let controller = cfg.controllers[(job % n_controllers) as usize];
        let parameters = sampling::draw(cfg.seed, index, nominal, cfg.spread);
        let exp = experiment(cfg, controller, parameters);
        let result = closed_loop::run(units, &exp, &mut recorder)
            .with_context(|| format!("sample {index}, {}", controller.name))
            .map(|(end, metrics)| SampleResult {
                index,
                controller,
                parameters,
                end,
                metrics,
            });
        let failed = result.is_err();
        if results.send(result).is_err() || failed {
            break;
        }
    }
    Ok(())
}

/// The run of one sample: the sweep's case on its plant with `controller`, the drawn
/// parameters in place of the case's.
pub fn experiment(
    cfg: &SweepConfig,
    controller: &Controller,
    parameters: PlantParameters,
) -> Experiment {
    let mut exp = Experiment::new(cfg.case, cfg.plant, controller, parameters);
    exp.parameters = parameters;
    exp.t_stop = cfg.t_stop;
    exp.step = cfg.step;
    exp
}

/// Position of a controller in `experiments/cases.toml`: the order of the result rows.
fn rank(c: &Controller) -> usize {
    cases::experiments()
        .controllers
        .iter()
        .position(|k| k.name == c.name)
        .unwrap_or(usize::MAX)
}

/// The results of this sweep read back from its rows (for example the rows of its shards,
/// gathered from a cluster): sorted as [`run`] sorts them, and checked to be every
/// (sample, controller) of the sweep exactly once, each sample with the parameters the sampler
/// draws for it (so rows of another seed or spread are refused). `nominal` are the plant's
/// nominal parameters.
pub fn from_rows(
    cfg: &SweepConfig,
    mut results: Vec<SampleResult>,
    nominal: &PlantParameters,
) -> Result<SweepOutcome> {
    results.sort_by_key(|r| (r.index, rank(r.controller)));
    let range = cfg.first..cfg.first + cfg.samples;
    let names = || {
        let names: Vec<&str> = cfg.controllers.iter().map(|c| c.name.as_str()).collect();
        names.join(", ")
    };
    if let Some(r) = results.iter().find(|r| {
        !range.contains(&r.index) || !cfg.controllers.iter().any(|c| c.name == r.controller.name)
    }) {
        return Err(anyhow!(
            "the rows have a run of sample {} with {}, not of this sweep (samples {}..{} with {})",
            r.index,
            r.controller.name,
            range.start,
            range.end,
            names()
        ));
    }
    if let Some(w) = results
        .windows(2)
        .find(|w| w[0].index == w[1].index && w[0].controller.name == w[1].controller.name)
    {
        return Err(anyhow!(
            "the rows have the run of sample {} with {} twice",
            w[0].index,
            w[0].controller.name
        ));
    }
    // In range, each once: the rows are complete when there are as many as runs.
    if (results.len() as u64) < cfg.jobs() {
        let missing = range
            .flat_map(|i| cfg.controllers.iter().map(move |c| (i, c)))
            .find(|(i, c)| {
                results
                    .binary_search_by_key(&(*i, rank(c)), |r| (r.index, rank(r.controller)))
                    .is_err()
            });
        if let Some((index, c)) = missing {
            return Err(anyhow!(
                "the rows have no run of sample {index} with {}",
                c.name
            ));
        }
    }
    if let Some(r) = results
        .iter()
        .find(|r| r.parameters != sampling::draw(cfg.seed, r.index, nominal, cfg.spread))
    {
        return Err(anyhow!(
            "the row of sample {} ({}) has parameters that are not the draw of seed {} with spread {}",
            r.index,
            r.controller.name,
            cfg.seed,
            cfg.spread
        ));
    }
    Ok(SweepOutcome {
        results,
        interrupted: false,
    })
}

/// Run the sweep; `on_result` sees each result as it arrives (for a progress bar).
pub fn run(
    cfg: &SweepConfig,
    stop: &AtomicBool,
    on_result: impl FnMut(&SampleResult),
) -> Result<SweepOutcome> {
    run_streaming(cfg, stop, on_result, |_| Ok(()))
}

/// Results that arrive out of order, handed on in the order of the result rows: by sample
/// index, then by the controllers' order in `experiments/cases.toml`. Jobs are taken in order,
/// so it holds at most about one result per worker.
struct InOrder {
    /// The ranks of the sweep's controllers, in row order.
    ranks: Vec<usize>,
    /// The sweep's first sample.
    first: u64,
    /// Position of the next row to hand on.
    next: u64,
    pending: BTreeMap<(u64, usize), SampleResult>,
}

impl InOrder {
    fn new(cfg: &SweepConfig) -> InOrder {
        let mut ranks: Vec<usize> = cfg.controllers.iter().map(|c| rank(c)).collect();
        ranks.sort_unstable();
        InOrder {
            ranks,
            first: cfg.first,
            next: 0,
            pending: BTreeMap::new(),
        }
    }

    fn key(r: &SampleResult) -> (u64, usize) {
        (r.index, rank(r.controller))
    }

    /// Adds `r` and hands on every result that is now next in order.
    fn push(&mut self, r: SampleResult, mut emit: impl FnMut(SampleResult)) {
        self.pending.insert(Self::key(&r), r);
        let n = self.ranks.len() as u64;
        while let Some(entry) = self.pending.first_entry() {
            let expected = (
                self.first + self.next / n,
                self.ranks[(self.next % n) as usize],
            );
            if *entry.key() != expected {
                break;
            }
            emit(entry.remove());
            self.next += 1;
        }
    }

    /// What is left (after an interruption), in row order.
    fn finish(self, emit: impl FnMut(SampleResult)) {
        self.pending.into_values().for_each(emit);
    }
}

/// Run the sweep; `on_result` sees each result as it arrives (for a progress bar), `on_row`
/// sees them in the order of the returned results (sample index, then the controllers' order
/// in `experiments/cases.toml`) as soon as every earlier one has arrived: the rows of
/// samples.csv are written as the sweep runs. An error of `on_row` stops the sweep.
pub fn run_streaming(
    cfg: &SweepConfig,
    stop: &AtomicBool,
    mut on_result: impl FnMut(&SampleResult),
    mut on_row: impl FnMut(&SampleResult) -> Result<()>,
) -> Result<SweepOutcome> {
    if cfg.controllers.is_empty() || cfg.workers == 0 {
        return Err(anyhow!(
            "a sweep needs at least one controller and one worker"
        ));
    }
    for (i, c) in cfg.controllers.iter().enumerate() {
        if cfg.controllers[..i].iter().any(|d| d.name == c.name) {
            return Err(anyhow!("controller {} is listed twice", c.name));
        }
    }
    let next_job = AtomicU64::new(0);
    // Bounded: workers wait instead of queueing results if the rows cannot be written as
    // fast as they arrive.
    let (tx, rx) = mpsc::sync_channel(4 * cfg.workers);
    let mut results = Vec::with_capacity(cfg.jobs() as usize);
    let mut in_order = InOrder::new(cfg);
    let mut first_error = None;
    let mut emit = |r: SampleResult, first_error: &mut Option<anyhow::Error>| {
        if first_error.is_none()
            && let Err(e) = on_row(&r)
        {
            stop.store(true, Ordering::Relaxed);
            *first_error = Some(e);
        }
        results.push(r);
    };
    std::thread::scope(|scope| {
        for id in 0..cfg.workers {
            let (tx, next_job) = (tx.clone(), &next_job);
            scope.spawn(move || {
                if let Err(e) = worker(cfg, id, next_job, stop, &tx) {
                    let _ = tx.send(Err(e));
                }
            });
        }
        drop(tx);
        for received in rx {
            match received {
                Ok(r) => {
                    on_result(&r);
                    in_order.push(r, |r| emit(r, &mut first_error));
                }
                Err(e) => {
                    // Stop the others; keep the first error to report.
                    stop.store(true, Ordering::Relaxed);
                    first_error.get_or_insert(e);
                }
            }
        }
    });
    in_order.finish(|r| emit(r, &mut first_error));
    if let Some(e) = first_error {
        return Err(e);
    }
    let interrupted = (results.len() as u64) < cfg.jobs();
    Ok(SweepOutcome {
        results,
        interrupted,
    })
}
