//! Instances are independent: 16 instances of each FMU, stepped concurrently on 8 threads
//! (each thread interleaving its instances step by step, of both FMUs at once), reproduce the
//! trajectories of the same instances run one after the other on one thread, bit for bit, even
//! while every thread also drives a third instance through error paths (rejected calls, logging,
//! FMU-state round trips, resets) in between. And handles stay exact while instances come and
//! go on many threads at once: a freed handle is refused at once on every thread, and a live
//! one keeps finding its own instance.

use std::sync::{Arc, Barrier};

use super::calling_sequence::drive;
use super::description::{Causality, Kind};
use super::fmu::{self, Fmu, Instance, OK};
use super::standard::State;

const INSTANCES_PER_FMU: usize = 16;
const THREADS: usize = 8;
const STEPS: usize = 400;

/// Input j of instance k at step n: a different smooth signal for every instance, inside the
/// variable's [min, max].
fn input(fmu: &Fmu, k: usize, j: usize, n: usize) -> f64 {
    let t = n as f64 * fmu.description.step_size;
    let x = 0.2 * ((1.0 + k as f64 + 0.37 * j as f64) * 3.0 * t).sin() + 0.01 * k as f64;
    let v = fmu
        .description
        .of_access(Kind::Real)
        .filter(|v| v.causality == Causality::Input)
        .nth(j)
        .expect("input");
    x.clamp(v.min.unwrap_or(f64::MIN), v.max.unwrap_or(f64::MAX))
}

struct Run<'a> {
    fmu: &'a Fmu,
    k: usize,
    inst: Instance<'a>,
    inputs: Vec<u32>,
    outputs: Vec<u32>,
    trace: Vec<u64>,
}

impl<'a> Run<'a> {
    fn new(fmu: &'a Fmu, k: usize) -> Run<'a> {
        let d = &fmu.description;
        let inst = drive(fmu, State::StepComplete, &format!("{}-{k}", fmu.id())).expect("init");
        let of = |c: Causality| -> Vec<u32> {
            d.of_access(Kind::Real)
                .filter(|v| v.causality == c)
                .map(|v| v.vr)
                .collect()
        };
        Run {
            fmu,
            k,
            inst,
            inputs: of(Causality::Input),
            outputs: of(Causality::Output),
            trace: Vec::with_capacity(STEPS * 8),
        }
    }

    fn step(&mut self, n: usize) {
        let d = &self.fmu.description;
        let u: Vec<f64> = (0..self.inputs.len())
            .map(|j| input(self.fmu, self.k, j, n))
            .collect();
        assert_eq!(self.inst.set_real(&self.inputs, &u), OK);
        let t = d.start_time + n as f64 * d.step_size;
        assert_eq!(
            self.inst.do_step(t, d.step_size),
            OK,
            "{} #{}",
            self.fmu.id(),
            self.k
        );
        let (s, y) = self.inst.get_real(&self.outputs);
        assert_eq!(s, OK);
        self.trace.extend(y.iter().map(|x| x.to_bits()));
    }
}

/// Error paths and state juggling on an unrelated instance.
fn disturb(inst: &Instance<'_>, n: usize) {
    let d = inst.d();
    match n % 4 {
        0 => {
            inst.initialize();
        }
        1 => {
            assert_eq!(inst.do_step(d.start_time, -1.0), fmu::ERROR);
            assert_eq!(inst.get_real(&[d.unused_vr()]).0, fmu::ERROR);
        }
        2 => {
            let (_, mut st) = inst.get_state();
            let bytes = inst.serialize(st);
            let (_, mut copy) = inst.deserialize(&bytes);
            assert_eq!(inst.set_state(copy), OK);
            inst.free_state(&mut copy);
            inst.free_state(&mut st);
        }
        _ => {
            assert_eq!(inst.reset(), OK);
        }
    }
    inst.sink.take();
}

fn sequential(fmu: &Fmu, k: usize) -> Vec<u64> {
    let mut run = Run::new(fmu, k);
    for n in 0..STEPS {
        run.step(n);
    }
    run.trace
}

#[test]
fn concurrent_instances_reproduce_sequential_trajectories_bit_for_bit() {
    let fmus = fmu::all();
    let expected: Vec<Vec<Vec<u64>>> = fmus
        .iter()
        .map(|f| (0..INSTANCES_PER_FMU).map(|k| sequential(f, k)).collect())
        .collect();
    // Deal the instances of all FMUs round-robin to the threads.
    let jobs: Vec<(usize, usize)> = (0..fmus.len())
        .flat_map(|f| (0..INSTANCES_PER_FMU).map(move |k| (f, k)))
        .collect();
    let barrier = Arc::new(Barrier::new(THREADS));
    let results: Vec<Vec<(usize, usize, Vec<u64>)>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..THREADS)
            .map(|thread| {
                let mine: Vec<(usize, usize)> =
                    jobs.iter().copied().skip(thread).step_by(THREADS).collect();
                let barrier = Arc::clone(&barrier);
                scope.spawn(move || {
                    // Instantiate on this thread, then start stepping together.
                    let mut runs: Vec<Run<'_>> =
                        mine.iter().map(|&(f, k)| Run::new(&fmus[f], k)).collect();
                    let noise = fmus[thread % fmus.len()].instance("noise");
                    barrier.wait();
                    for n in 0..STEPS {
                        for run in runs.iter_mut() {
                            run.step(n);
                        }
                        disturb(&noise, n);
                    }
                    mine.iter()
                        .zip(runs)
                        .map(|(&(f, k), run)| (f, k, run.trace))
                        .collect()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("worker panicked"))
            .collect()
    });
    let mut compared = 0;
    for (f, k, trace) in results.into_iter().flatten() {
        let id = fmus[f].id();
        assert_eq!(
            trace.len(),
            expected[f][k].len(),
            "{id} #{k}: trajectory length"
        );
        if let Some(i) = trace.iter().zip(&expected[f][k]).position(|(a, b)| a != b) {
            panic!(
                "{id} #{k}: concurrent run differs from the sequential one at sample {i}: {} vs {}",
                f64::from_bits(trace[i]),
                f64::from_bits(expected[f][k][i])
            );
        }
        compared += 1;
    }
    assert_eq!(compared, fmus.len() * INSTANCES_PER_FMU);
    // Different instances did get different inputs (otherwise the check proves little).
    for (f, runs) in expected.iter().enumerate() {
        assert_ne!(
            runs[0],
            runs[1],
            "{}: instances 0 and 1 identical",
            fmus[f].id()
        );
    }
    eprintln!(
        "{compared} instances ({} FMUs x {INSTANCES_PER_FMU}) on {THREADS} threads, {STEPS} steps each: bit-identical",
        fmus.len()
    );
}

/// The instance table's lookup cache (64 slots shared by every thread of the process) is filled,
/// evicted and emptied by 8 threads at once, each creating and freeing short-lived instances
/// (thousands of handles, so slots are shared) while it steps a long-lived one: every freed
/// handle is refused on the next call, every live one answers.
#[test]
fn handles_stay_exact_while_instances_come_and_go_on_many_threads() {
    const ROUNDS: usize = 300;
    let fmus = fmu::all();
    let barrier = Arc::new(Barrier::new(THREADS));
    std::thread::scope(|scope| {
        for thread in 0..THREADS {
            let fmu = &fmus[thread % fmus.len()];
            let barrier = Arc::clone(&barrier);
            scope.spawn(move || {
                let d = &fmu.description;
                let long_lived = drive(fmu, State::StepComplete, "long-lived").expect("init");
                barrier.wait();
                for n in 0..ROUNDS {
                    let short_lived = fmu.instance("short-lived");
                    let stale = short_lived.c;
                    assert_eq!(short_lived.reset(), OK, "{} round {n}", fmu.id());
                    short_lived.free();
                    assert_eq!(
                        unsafe { fmu.lib.fmi2Reset(stale) },
                        fmu::ERROR,
                        "{}: a freed handle was answered (round {n})",
                        fmu.id()
                    );
                    let t = d.start_time + n as f64 * d.step_size;
                    assert_eq!(
                        long_lived.do_step(t, d.step_size),
                        OK,
                        "{}: the live instance was lost (round {n})",
                        fmu.id()
                    );
                }
            });
        }
    });
}
