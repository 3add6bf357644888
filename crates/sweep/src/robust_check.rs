//! Validation of a controller on random plants of the +-20 % box through the packaged FMUs:
//! for each sample i (the ten physical parameters drawn as the sweep draws them, seed S,
//! stream i, see [`sampling`]), the runs of the robust design's bounds (`heli_design::robust`:
//! the paper's step, the hardware step with the amplifier limits on, the paper's disturbance),
//! each to t_stop of `experiments/cases.toml`, on the [`Master`]. The same metrics and bounds as
//! the design's in-process evaluation; worker threads each own a master.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;

use anyhow::{Context, Result, anyhow};
use heli_design::robust::{self, Horizon, PlantOutcomes, SCENARIOS};
use heli_models::cases::{Controller, StartValues};
use heli_models::experiment::{Flow, Record};

use crate::fmus::FmuPaths;
use crate::master::Master;
use crate::sampling;

#[derive(Debug, Clone)]
pub struct CheckConfig {
    pub fmus: FmuPaths,
    pub samples: u64,
    pub spread: f64,
    pub seed: u64,
    pub controller: &'static Controller,
    pub workers: usize,
}

/// The runs of one plant through `master`.
pub fn check_plant(
    master: &mut Master,
    controller: &Controller,
    parameters: robust::PlantParameters,
    rec: &mut Record,
) -> Result<PlantOutcomes> {
    let mut outcomes = Vec::with_capacity(SCENARIOS.len());
    for sc in SCENARIOS {
        let exp = robust::experiment(
            sc,
            controller,
            &StartValues::new(),
            parameters,
            Horizon::full(),
        );
        rec.clear();
        let end = master.run(&exp, |s| {
            if !s.angles_bounded() {
                return Flow::Stop;
            }
            rec.push(s);
            Flow::Continue
        })?;
        outcomes.push(robust::outcome(sc, &exp, end, rec));
    }
    Ok(PlantOutcomes {
        parameters,
        outcomes,
    })
}

/// Every sample of `cfg`, in the order of the sample index; `on_plant` sees each as it
/// arrives (a progress bar); `stop` ends the check early (the results so far are returned).
pub fn run(
    cfg: &CheckConfig,
    stop: &AtomicBool,
    mut on_plant: impl FnMut(&PlantOutcomes),
) -> Result<Vec<(u64, PlantOutcomes)>> {
    if cfg.workers == 0 {
        return Err(anyhow!("a check needs at least one worker"));
    }
    let next = AtomicU64::new(0);
    let (tx, rx) = mpsc::channel::<Result<(u64, PlantOutcomes)>>();
    let mut results = Vec::with_capacity(cfg.samples as usize);
    let mut first_error = None;
    std::thread::scope(|scope| {
        for id in 0..cfg.workers {
            let (tx, next) = (tx.clone(), &next);
            scope.spawn(move || {
                let work = || -> Result<()> {
                    let mut master = Master::new(&cfg.fmus, &format!("check{id}"))
                        .with_context(|| format!("worker {id}: loading the FMUs"))?;
                    let nominal = master.nominal_parameters();
                    let mut rec = Record::default();
                    while !stop.load(Ordering::Relaxed) {
                        let index = next.fetch_add(1, Ordering::Relaxed);
                        if index >= cfg.samples {
                            break;
                        }
                        let p = sampling::draw(cfg.seed, index, &nominal, cfg.spread);
                        let r = check_plant(&mut master, cfg.controller, p, &mut rec)
                            .with_context(|| format!("sample {index}"))
                            .map(|o| (index, o));
                        let failed = r.is_err();
                        if tx.send(r).is_err() || failed {
                            break;
                        }
                    }
                    Ok(())
                };
                if let Err(e) = work() {
                    let _ = tx.send(Err(e));
                }
            });
        }
        drop(tx);
        for received in rx {
            match received {
                Ok(r) => {
                    on_plant(&r.1);
                    results.push(r);
                }
                Err(e) => {
                    stop.store(true, Ordering::Relaxed);
                    first_error.get_or_insert(e);
                }
            }
        }
    });
    if let Some(e) = first_error {
        return Err(e);
    }
    results.sort_by_key(|r| r.0);
    Ok(results)
}
