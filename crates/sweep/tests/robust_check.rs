//! The committed robust design through the packaged FMUs (`dist/`, written by `cargo xtask
//! dist`): its bounds on random plants of the +-20 % box (drawn as the sweep draws them, with a
//! seed of this test; the design searched on Halton points and vertices only), and the FMU master
//! giving the numbers of the design's in-process evaluation.

use std::sync::atomic::AtomicBool;

use heli_design::robust::{self, BOUNDS, Bounds, Horizon, SCENARIOS, WorstCase, evaluate_plants};
use heli_models::cases::{StartValues, experiments};
use heli_models::experiment::Record;
use heli_sweep::fmus::FmuPaths;
use heli_sweep::master::Master;
use heli_sweep::robust_check::{self, CheckConfig, check_plant};
use heli_sweep::sampling;

/// The controller of experiments/cases.toml that holds the robust design: the FMU's defaults.
const ROBUST: &str = "pi_sfb_pio";
/// Plants of the box check (3 runs of 10 s each through the FMUs).
const PLANTS: u64 = 300;
const SEED: u64 = 20_261_223;

fn paths() -> FmuPaths {
    FmuPaths::of_source_tree().expect("the FMUs: run `cargo xtask dist` (or `cargo xtask test`)")
}

/// What docs/design.md states of the set on the box: every bound but the settling time, which
/// gives (the worst corner settles in 1.77 s, not 1.5 s): it is within 1.8 s.
const ON_THE_BOX: Bounds = Bounds {
    settling_time: 1.8,
    ..BOUNDS
};

/// Every random plant meets what the docs state: overshoot <= 1 %, 2 % settling within 1.8 s
/// (paper step; hardware step with the limits on), the disturbance rejected within 2 s, every
/// run completed.
#[test]
fn the_robust_set_meets_the_bounds_on_random_box_plants() {
    let cfg = CheckConfig {
        fmus: paths(),
        samples: PLANTS,
        spread: robust::SPREAD,
        seed: SEED,
        controller: experiments().controller(ROBUST).unwrap(),
        workers: std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get),
    };
    let results = robust_check::run(&cfg, &AtomicBool::new(false), |_| {}).unwrap();
    assert_eq!(results.len() as u64, PLANTS);
    assert!(results.iter().enumerate().all(|(i, r)| r.0 == i as u64));
    let plants: Vec<_> = results.into_iter().map(|r| r.1).collect();
    let worst = WorstCase::of(&plants);
    assert!(worst.meets(&ON_THE_BOX), "{}", worst.report());
}

/// The FMU master and the in-process evaluation of the design give the same metrics on the
/// same plants (the scheme and the models are the same; 1e-9 relative).
#[test]
fn the_fmu_master_gives_the_in_process_numbers() {
    let controller = experiments().controller(ROBUST).unwrap();
    let mut master = Master::new(&paths(), "robust").unwrap();
    let nominal = master.nominal_parameters();
    let plants: Vec<_> = (0..2)
        .map(|i| sampling::draw(SEED, i, &nominal, 0.2))
        .collect();
    let mut rec = Record::default();
    let through_fmus: Vec<_> = plants
        .iter()
        .map(|p| check_plant(&mut master, controller, *p, &mut rec).unwrap())
        .collect();
    let in_process = evaluate_plants(
        controller,
        &StartValues::new(),
        &plants,
        &SCENARIOS,
        Horizon::full(),
        2,
    );
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(1.0);
    for (f, i) in through_fmus.iter().zip(&in_process) {
        for (a, b) in f.outcomes.iter().zip(&i.outcomes) {
            let (a, b) = (a.as_ref().unwrap(), b.as_ref().unwrap());
            for (x, y) in a.axes().iter().zip(b.axes()) {
                assert!(close(x.overshoot_percent, y.overshoot_percent));
                assert!(close(x.ise, y.ise));
                assert_eq!(x.settling_time.is_some(), y.settling_time.is_some());
                assert!(close(x.settling_or(0.0), y.settling_or(0.0)));
            }
            for (x, y) in a.late_error.iter().zip(&b.late_error) {
                assert!(close(*x, *y));
            }
        }
    }
}
