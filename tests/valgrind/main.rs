//! The workload that `tests/valgrind/run.sh` runs under valgrind memcheck: for every FMU,
//! 1,000 cycles of instantiate / initialize / step / FMU state round trip / error paths / free,
//! and for an FMU that declares Model Exchange as many Model Exchange lives (event and
//! continuous-time mode, states, derivatives, directional derivatives, FMU state, an error).
//! Without valgrind it is an ordinary (fast) test that the cycle works; under memcheck it must
//! show zero definitely-lost bytes and zero invalid reads or writes.
//!
//! `HELI_MEMCHECK_CYCLES` overrides the number of cycles.

// Shared with the conformance suite, which uses all of it; this workload uses a part.
#[allow(dead_code)]
#[path = "../conformance/description.rs"]
mod description;
#[allow(dead_code)]
#[path = "../conformance/fmu.rs"]
mod fmu;
#[allow(dead_code)]
#[path = "../conformance/log_sink.rs"]
mod log_sink;

use std::ffi::c_char;

use description::{Causality, Kind};
use fmu::{CO_SIMULATION, ERROR, Fmu, MODEL_EXCHANGE, OK};

fn cycles() -> usize {
    std::env::var("HELI_MEMCHECK_CYCLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000)
}

fn vrs(fmu: &Fmu, c: Causality) -> Vec<u32> {
    fmu.description
        .of_access(Kind::Real)
        .filter(|v| v.causality == c)
        .map(|v| v.vr)
        .collect()
}

/// FMU state round trip: get, serialize, deserialize, set, free the copy. Returns the first
/// state (still live) and its bytes.
fn state_round_trip(inst: &fmu::Instance<'_>) -> (fmu::fmi2FMUstate, Vec<u8>) {
    let (s, st) = inst.get_state();
    assert_eq!(s, OK);
    let bytes = inst.serialize(st);
    let (s, mut copy) = inst.deserialize(&bytes);
    assert_eq!(s, OK);
    assert_eq!(inst.set_state(copy), OK);
    assert_eq!(inst.free_state(&mut copy), OK);
    (st, bytes)
}

/// One life of one instance, through the normal path and some error paths.
fn cycle(fmu: &Fmu, n: usize) {
    let d = &fmu.description;
    let inputs = vrs(fmu, Causality::Input);
    let outputs = vrs(fmu, Causality::Output);
    // Every tenth instance without logging, so both logger paths run.
    let inst = fmu
        .try_instance(&format!("memcheck-{n}"), !n.is_multiple_of(10))
        .expect("instance");
    inst.initialize();
    let mut t = d.start_time;
    for k in 0..3 {
        let u = vec![0.01 * (k + n % 7) as f64; inputs.len()];
        assert_eq!(inst.set_real(&inputs, &u), OK);
        assert_eq!(inst.do_step(t, d.step_size), OK);
        t += d.step_size;
        let (s, y) = inst.get_real(&outputs);
        assert_eq!(s, OK);
        assert!(y.iter().all(|x| x.is_finite()));
    }
    let (mut st, bytes) = state_round_trip(&inst);
    // Overwrite a live state in place, then leave it for fmi2FreeInstance to release.
    assert_eq!(unsafe { inst.lib().fmi2GetFMUstate(inst.c, &mut st) }, OK);
    // Error paths: a corrupted state, an unknown reference, a bad step, a bad category.
    let mut bad = bytes.clone();
    bad[bytes.len() / 2] ^= 0x40;
    assert_eq!(inst.deserialize(&bad).0, ERROR);
    assert_eq!(inst.get_real(&[d.unused_vr()]).0, ERROR);
    assert_eq!(inst.do_step(t, -1.0), ERROR);
    assert_eq!(inst.set_debug_logging(true, &["noSuchCategory"]), ERROR);
    let mut size = 0usize;
    let huge = unsafe {
        inst.lib()
            .fmi2SerializeFMUstate(inst.c, st, std::ptr::null_mut::<c_char>(), usize::MAX)
    };
    assert_eq!(huge, ERROR);
    unsafe { inst.lib().fmi2SerializedFMUstateSize(inst.c, st, &mut size) };
    // Recover and finish normally.
    assert_eq!(inst.reset(), OK);
    inst.initialize();
    assert_eq!(inst.do_step(d.start_time, d.step_size), OK);
    assert_eq!(inst.terminate(), OK);
    // Dropping the wrapper calls fmi2FreeInstance, with one FMU state still live.
    let stale = inst.c;
    drop(inst);
    // The freed handle: calls are errors and a second free is ignored, without reading the
    // freed memory (memcheck would report it).
    unsafe {
        assert_eq!(fmu.lib.fmi2DoStep(stale, t, d.step_size, 1), ERROR);
        fmu.lib.fmi2FreeInstance(stale);
    }
    if n.is_multiple_of(50) {
        // A rejected instantiation allocates nothing that outlives it.
        let sink = log_sink::LogSink::default();
        let callbacks = fmu::callbacks(&sink);
        let c = unsafe {
            fmu.lib.fmi2Instantiate(
                c"rejected".as_ptr(),
                CO_SIMULATION,
                c"{not-a-guid}".as_ptr(),
                std::ptr::null(),
                &callbacks,
                0,
                1,
            )
        };
        assert!(c.is_null());
    }
}

/// One Model Exchange life: the importer's integration loop for a few explicit Euler steps.
fn me_cycle(fmu: &Fmu, n: usize) {
    let d = &fmu.description;
    let nx = d.n_states;
    let inputs = vrs(fmu, Causality::Input);
    let outputs = vrs(fmu, Causality::Output);
    let inst = fmu
        .try_instance_of(
            &format!("memcheck-me-{n}"),
            !n.is_multiple_of(10),
            MODEL_EXCHANGE,
        )
        .expect("Model Exchange instance");
    let lib = inst.lib();
    assert_eq!(inst.setup(), OK);
    assert_eq!(inst.enter_init(), OK);
    assert!(inst.exit_init() <= fmu::WARNING);
    let mut info = fmi::fmi2::binding::fmi2EventInfo {
        newDiscreteStatesNeeded: 0,
        terminateSimulation: 0,
        nominalsOfContinuousStatesChanged: 0,
        valuesOfContinuousStatesChanged: 0,
        nextEventTimeDefined: 0,
        nextEventTime: 0.0,
    };
    let mut x = vec![0.0; nx];
    let mut dx = vec![0.0; nx];
    unsafe {
        assert_eq!(lib.fmi2NewDiscreteStates(inst.c, &mut info), OK);
        assert_eq!(lib.fmi2EnterContinuousTimeMode(inst.c), OK);
        assert_eq!(lib.fmi2GetContinuousStates(inst.c, x.as_mut_ptr(), nx), OK);
        let h = 1e-3;
        for k in 0..3 {
            let u = vec![0.01 * (k + n % 7) as f64; inputs.len()];
            assert_eq!(inst.set_real(&inputs, &u), OK);
            assert_eq!(lib.fmi2GetDerivatives(inst.c, dx.as_mut_ptr(), nx), OK);
            for (xi, di) in x.iter_mut().zip(&dx) {
                *xi += h * di;
            }
            assert_eq!(
                lib.fmi2SetTime(inst.c, d.start_time + (k + 1) as f64 * h),
                OK
            );
            assert_eq!(lib.fmi2SetContinuousStates(inst.c, x.as_ptr(), nx), OK);
            let (mut event, mut stop) = (0, 0);
            assert_eq!(
                lib.fmi2CompletedIntegratorStep(inst.c, 1, &mut event, &mut stop),
                OK
            );
            assert_eq!(inst.get_real(&outputs).0, OK);
        }
        if d.capabilities.provides_directional_derivative {
            let mut out = vec![0.0; outputs.len()];
            let seed = vec![1.0; inputs.len()];
            assert_eq!(
                lib.fmi2GetDirectionalDerivative(
                    inst.c,
                    outputs.as_ptr(),
                    outputs.len(),
                    inputs.as_ptr(),
                    inputs.len(),
                    seed.as_ptr(),
                    out.as_mut_ptr()
                ),
                OK
            );
        }
        let (mut st, _) = state_round_trip(&inst);
        assert_eq!(inst.free_state(&mut st), OK);
        // An error (wrong nx), recovery, termination.
        assert_eq!(
            lib.fmi2SetContinuousStates(inst.c, x.as_ptr(), nx + 1),
            ERROR
        );
        assert_eq!(inst.reset(), OK);
        assert_eq!(inst.setup(), OK);
        assert_eq!(inst.enter_init(), OK);
        assert!(inst.exit_init() <= fmu::WARNING);
        assert_eq!(lib.fmi2EnterEventMode(inst.c), OK);
        assert_eq!(inst.terminate(), OK);
    }
}

#[test]
fn instantiate_step_free_cycles() {
    let n = cycles();
    for fmu in fmu::all() {
        for i in 0..n {
            cycle(fmu, i);
            if fmu.description.model_exchange {
                me_cycle(fmu, i);
            }
        }
        eprintln!("{}: {n} cycles", fmu.id());
    }
}
