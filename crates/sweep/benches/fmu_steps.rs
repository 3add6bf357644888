//! Benchmarks of the FMUs through the C ABI (the `fmi` crate's importer, as the master calls
//! them), of whole closed loops in the Rust master, of one Model Exchange derivative evaluation
//! against one Co-Simulation step (`heli_sweep::call_cost`), and of the model's floor (the same
//! closed loop on the models in process; the bare right-hand side, one RK4 step, the
//! controller's exact step) for comparison.
//!
//! Each FMU-level measurement runs blocks of one 10 s run (10,000 steps of 1 ms) from a freshly
//! initialized instance; only the doStep loop is timed (reset and initialization are not).
//! Run with `cargo bench -p heli_sweep` (or `cargo xtask bench`); FMUs from `dist/`.
//!
//! Every figure is the CPU time of the benchmarking thread (`CLOCK_THREAD_CPUTIME_ID`), not
//! wall time: on a shared machine a loaded core stretches wall time by the share other
//! processes take, CPU time much less.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmu_model::Model;
use heli_models::cases::{StartValue, StartValues, experiments};
use heli_models::controller::Controller;
use heli_models::controller::exact_step::Discretization;
use heli_models::controller::state_space::{InputMatrix, StateMatrix, controller_dynamics};
use heli_models::experiment::{Experiment, InProcess, Record, communication_points};
use heli_models::plant::HeliParams;
use heli_models::plant::dynamics::nonlinear_rhs;
use heli_sweep::closed_loop;
use heli_sweep::fmus::{Fmu, FmuPaths};
use heli_sweep::master::Master;
use nalgebra::SVector;

const H: f64 = 1e-3;

/// CPU time used by this thread so far.
fn cpu_now() -> Duration {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid clock id and a valid out pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    Duration::new(t.tv_sec as u64, t.tv_nsec as u32)
}

/// `iters` calls of `f`, timed in thread CPU time (for `Bencher::iter_custom`).
fn cpu_time<R>(iters: u64, mut f: impl FnMut() -> R) -> Duration {
    let t0 = cpu_now();
    for _ in 0..iters {
        black_box(f());
    }
    cpu_now() - t0
}
const BLOCK: usize = 10_000;

fn fmu_paths() -> FmuPaths {
    FmuPaths::of_source_tree().expect("run `cargo xtask dist` first")
}

/// Gravity feed-forward of the paper's parameters at pitch 0, plus 0.5 V on each motor: a
/// non-trivial, bounded motion (no denormals, no divergence) over every block.
const PLANT_INPUTS: [f64; 4] = [12.53297 + 0.5, -3.812112 + 0.5, 0.0, 0.0];

struct Fixture {
    // The instance is freed before its FMU's unzipped directory is deleted.
    instance: InstanceCS,
    fmu: Fmu,
    start: StartValues,
}

/// A fresh instance of `fmu`, initialized with the given start values.
fn fixture(fmu: &std::path::Path, start: StartValues) -> Fixture {
    let fmu = Fmu::load(fmu).unwrap();
    let instance = fmu.import.instantiate_cs("bench", false, false).unwrap();
    let mut f = Fixture {
        instance,
        fmu,
        start,
    };
    init(&mut f, true);
    f
}

fn init(f: &mut Fixture, fresh: bool) {
    let instance = &mut f.instance;
    if !fresh {
        Common::terminate(instance).unwrap();
        Common::reset(instance).unwrap();
    }
    Common::setup_experiment(instance, None, 0.0, None).unwrap();
    let values = f.fmu.typed(&f.start).unwrap();
    Common::set_boolean(instance, &values.boolean.0, &values.boolean.1).unwrap();
    Common::set_integer(instance, &values.integer.0, &values.integer.1).unwrap();
    Common::set_real(instance, &values.real.0, &values.real.1).unwrap();
    Common::enter_initialization_mode(instance).unwrap();
    Common::exit_initialization_mode(instance).unwrap();
}

fn start(values: &[(&str, StartValue)]) -> StartValues {
    values
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect()
}

/// How the communication points advance.
#[derive(Clone, Copy)]
enum Steps<'a> {
    /// t_{k+1} = t_k + h: every doStep gets the same h.
    Equal(f64),
    /// The given points (the fmpy driver's k h): steps t_{k+1} - t_k.
    Points(&'a [f64]),
}

/// Time `iters` doSteps in blocks of [`BLOCK`], re-initializing between blocks (untimed).
fn time_steps(f: &mut Fixture, inputs: &[(u32, f64)], steps: Steps<'_>, iters: u64) -> Duration {
    let (vrs, values): (Vec<u32>, Vec<f64>) = inputs.iter().copied().unzip();
    let mut total = Duration::ZERO;
    let mut done = 0u64;
    while done < iters {
        init(f, false);
        Common::set_real(&mut f.instance, &vrs, &values).unwrap();
        let n = (iters - done).min(BLOCK as u64) as usize;
        let t0 = cpu_now();
        match steps {
            Steps::Equal(h) => {
                let mut t = 0.0;
                for _ in 0..n {
                    f.instance.do_step(t, h, true).unwrap();
                    t += h;
                }
            }
            Steps::Points(p) => {
                for k in 0..n {
                    f.instance.do_step(p[k], p[k + 1] - p[k], true).unwrap();
                }
            }
        }
        total += cpu_now() - t0;
        done += n as u64;
    }
    total
}

fn plant_steps(c: &mut Criterion) {
    let paths = fmu_paths();
    let mut group = c.benchmark_group("plant_doStep_1ms");
    for plant in &experiments().plants {
        let mut f = fixture(&paths.plant, plant.plant_start.clone());
        let vrs = f.fmu.vrs(["V_p", "V_y", "d_p", "d_y"]).unwrap();
        let inputs: Vec<(u32, f64)> = vrs.into_iter().zip(PLANT_INPUTS).collect();
        group.bench_function(&plant.name, |b| {
            b.iter_custom(|iters| time_steps(&mut f, &inputs, Steps::Equal(H), iters))
        });
    }
    group.finish();
}

fn controller_steps(c: &mut Criterion) {
    let paths = fmu_paths();
    // The fmpy driver's communication points: steps t_{k+1} - t_k that vary in the last bits.
    let driver = communication_points(BLOCK as f64 * H, H).unwrap();
    let mut group = c.benchmark_group("controller_doStep_1ms");
    let cases = [
        ("pi_sfb_pio, equal steps", "pi_sfb_pio", Steps::Equal(H)),
        (
            "pi_sfb_pio, driver's steps",
            "pi_sfb_pio",
            Steps::Points(&driver),
        ),
        ("lqr", "lqr", Steps::Equal(H)),
    ];
    for (label, mode, steps) in cases {
        let mut f = fixture(
            &paths.controller,
            start(&[
                ("mode", StartValue::Item(mode.into())),
                ("gravity_ff", StartValue::Boolean(true)),
            ]),
        );
        let vrs = f
            .fmu
            .vrs([
                "pitch",
                "yaw",
                "pitch_rate",
                "yaw_rate",
                "pitch_ref",
                "yaw_ref",
            ])
            .unwrap();
        let inputs: Vec<(u32, f64)> = vrs
            .into_iter()
            .zip([0.5, 0.5, 0.1, 0.1, 1.0, 1.0])
            .collect();
        group.bench_function(label, |b| {
            b.iter_custom(|iters| time_steps(&mut f, &inputs, steps, iters))
        });
    }
    group.finish();
}

/// A 10 s closed loop of the sweep (reset, initialization and metrics included) through the
/// FMUs in the Rust master, and the same run on the models called in process, without the FMI
/// layer: the sweep's floor (`heli_sweep sweep --in-process`).
fn closed_loops(c: &mut Criterion) {
    let paths = fmu_paths();
    let mut master = Master::new(&paths, "bench").unwrap();
    let mut in_process = InProcess::default();
    let nominal = master.nominal_parameters();
    let mut recorder = Record::default();
    let mut group = c.benchmark_group("closed_loop_10s_master");
    group.sample_size(10);
    for name in ["pi_sfb_pio", "lqr"] {
        let mut exp = Experiment::named("nominal", "nonlinear", name).unwrap();
        exp.parameters = nominal;
        group.bench_function(name, |b| {
            b.iter_custom(|n| {
                cpu_time(n, || {
                    closed_loop::run(&mut master, &exp, &mut recorder).unwrap()
                })
            })
        });
        group.bench_function(format!("{name} in process (floor)"), |b| {
            b.iter_custom(|n| {
                cpu_time(n, || {
                    closed_loop::run(&mut in_process, &exp, &mut recorder).unwrap()
                })
            })
        });
    }
    group.finish();
}

/// The cost of one call through the `fmi` crate against the same call through the raw fmi-sys
/// binding (dlopen of the same unzipped library, function pointers, no wrapper): fmi2GetReal of
/// the plant's four outputs, on two initialized instances of the same library. The difference
/// is the `fmi` crate's own cost per call; the raw figure is the FMU's own cost plus an
/// indirect call.
fn per_call(c: &mut Criterion) {
    use fmi::fmi2::binding;
    use fmi::traits::FmiImport;
    let paths = fmu_paths();
    let mut f = fixture(&paths.plant, StartValues::new());
    let vrs: Vec<u32> = f
        .fmu
        .vrs(heli_models::experiment::MEASUREMENTS)
        .unwrap()
        .to_vec();
    let raw = f.fmu.import.binding("heli_plant").unwrap();
    let name = c"raw";
    let guid = std::ffi::CString::new(f.fmu.description.guid.clone()).unwrap();
    let callbacks = binding::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    // SAFETY: the arguments are what fmi2Instantiate expects; the component is freed below,
    // before `raw` (and the library) go.
    let component = unsafe {
        raw.fmi2Instantiate(
            name.as_ptr(),
            binding::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            c"".as_ptr(),
            &callbacks,
            0,
            0,
        )
    };
    assert!(!component.is_null());
    // SAFETY: a live component of this library.
    unsafe {
        assert_eq!(raw.fmi2SetupExperiment(component, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(raw.fmi2EnterInitializationMode(component), 0);
        assert_eq!(raw.fmi2ExitInitializationMode(component), 0);
    }
    let mut group = c.benchmark_group("fmi2GetReal_4_values");
    let mut out = [0.0; 4];
    group.bench_function("fmi crate (Common::get_real)", |b| {
        b.iter_custom(|n| {
            cpu_time(n, || {
                Common::get_real(&mut f.instance, black_box(&vrs), &mut out).unwrap()
            })
        })
    });
    group.bench_function("raw fmi-sys binding", |b| {
        b.iter_custom(|n| {
            cpu_time(n, || {
                // SAFETY: a live component, arrays of 4.
                let status = unsafe {
                    raw.fmi2GetReal(component, black_box(vrs.as_ptr()), 4, out.as_mut_ptr())
                };
                assert_eq!(status, 0);
            })
        })
    });
    group.finish();
    // SAFETY: freed once; no call follows.
    unsafe { raw.fmi2FreeInstance(component) };
}

/// One Model Exchange derivative evaluation against one Co-Simulation step of 1 ms, each
/// through the C ABI as a host calls them (`heli_sweep::call_cost` says what each counts), for
/// the plant and the controller. After criterion's figures, the ratios of one interleaved run
/// (the median of 7 rounds of 100,000 calls each) are printed. The CS steps run in blocks of
/// [`BLOCK`] from t = 0 (the restart between blocks is not timed).
fn me_derivatives_vs_cs_step(c: &mut Criterion) {
    use heli_sweep::call_cost::{
        CsStep, MeEvaluation, Workload, controller_workload, plant_workload,
    };
    let paths = fmu_paths();
    let fmus: [(&str, &std::path::Path, Workload); 2] = [
        ("plant", &paths.plant, plant_workload()),
        ("controller", &paths.controller, controller_workload()),
    ];
    let mut group = c.benchmark_group("me_derivatives_vs_cs_step");
    let mut pairs = Vec::new();
    for (name, path, w) in &fmus {
        let mut me = MeEvaluation::new(path, w).unwrap();
        let mut cs = CsStep::new(path, w).unwrap();
        group.bench_function(format!("{name} ME derivative evaluation"), |b| {
            b.iter_custom(|n| cpu_time(n, || me.evaluate()))
        });
        group.bench_function(format!("{name} CS step 1 ms"), |b| {
            b.iter_custom(|n| cs_steps(&mut cs, n))
        });
        pairs.push((name, me, cs));
    }
    group.finish();
    for (name, mut me, mut cs) in pairs {
        const CALLS: u64 = 100_000;
        let mut rounds: Vec<(f64, f64)> = (0..7)
            .map(|_| {
                let m = cpu_time(CALLS, || me.evaluate()).as_secs_f64() / CALLS as f64;
                let s = cs_steps(&mut cs, CALLS).as_secs_f64() / CALLS as f64;
                (m, s)
            })
            .collect();
        rounds.sort_by(|a, b| (a.0 / a.1).total_cmp(&(b.0 / b.1)));
        let (m, s) = rounds[rounds.len() / 2];
        println!(
            "{name}: ME derivative evaluation {:.1} ns, CS step {:.1} ns, ratio ME/CS = {:.3} (median round of 7 x {CALLS} calls, thread CPU time)",
            m * 1e9,
            s * 1e9,
            m / s
        );
    }
}

/// `n` CS steps in blocks of [`BLOCK`] from t = 0; only the steps are timed.
fn cs_steps(cs: &mut heli_sweep::call_cost::CsStep, n: u64) -> Duration {
    let mut total = Duration::ZERO;
    let mut done = 0;
    while done < n {
        cs.restart().unwrap();
        let block = (n - done).min(BLOCK as u64);
        total += cpu_time(block, || cs.step());
        done += block;
    }
    total
}

/// The floor of the model: what a step costs without any FMI layer.
fn floor(c: &mut Criterion) {
    let p = HeliParams::PAPER;
    let mut group = c.benchmark_group("floor");
    let x = [0.3, 0.2, 0.5, -0.4];
    let u = [13.0, -3.3];
    group.bench_function("nonlinear_rhs", |b| {
        b.iter_custom(|n| {
            cpu_time(n, || {
                nonlinear_rhs(black_box(&p), black_box(&x), black_box(u))
            })
        })
    });
    group.bench_function("rk4_step_1ms (4 rhs)", |b| {
        b.iter_custom(|n| {
            cpu_time(n, || {
                heli_models::ode::integrate(
                    |x| nonlinear_rhs(&p, x, u),
                    black_box(&x),
                    black_box(H),
                    H,
                )
            })
        })
    });
    let params = Controller::new().params();
    let (fm, gm): (StateMatrix, InputMatrix) =
        controller_dynamics(&params.gains, &params.b, &params.nominal);
    let d = Discretization::new(&fm, &gm, H).unwrap();
    let s = SVector::<f64, 8>::from_fn(|i, _| 0.1 * i as f64);
    let w = SVector::<f64, 4>::new(1.0, 1.0, 0.5, 0.5);
    group.bench_function("controller_exact_step (phi s + gamma w)", |b| {
        b.iter_custom(|n| {
            cpu_time(n, || {
                black_box(&d.phi) * black_box(&s) + black_box(&d.gamma) * black_box(&w)
            })
        })
    });
    group.bench_function("controller_discretization (12x12 expm)", |b| {
        b.iter_custom(|n| {
            cpu_time(n, || {
                Discretization::new(black_box(&fm), black_box(&gm), black_box(H)).unwrap()
            })
        })
    });
    group.finish();
}

criterion_group!(
    benches,
    plant_steps,
    controller_steps,
    closed_loops,
    per_call,
    me_derivatives_vs_cs_step,
    floor
);
criterion_main!(benches);
