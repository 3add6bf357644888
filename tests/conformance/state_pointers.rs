//! The `fmi2FMUstate*` arguments of fmi2GetFMUstate, fmi2FreeFMUstate and
//! fmi2DeSerializeFMUstate, the one place where the FMU writes through an importer's pointer.
//!
//! What each case must return (docs/fmi.md, "FMU states"):
//!
//! | the argument points to                        | Get            | Free            | DeSerialize    |
//! |-----------------------------------------------|----------------|-----------------|----------------|
//! | unmapped memory                               | fmi2Error      | fmi2Error       | fmi2Error      |
//! | read-only memory holding null                 | fmi2Error      | fmi2OK (no-op)  | fmi2Error      |
//! | read-only memory holding a live state         | fmi2OK         | fmi2Error, live | fmi2OK         |
//! | a misaligned address                          | fmi2Error      | fmi2Error       | fmi2Error      |
//! | freed heap memory                             | fmi2Error or fmi2OK, never a crash              |
//! | (it is) a live state, passed by value         | fmi2OK + warning, used as that state             |
//!
//! The last row is how fmusim (Reference-FMUs v0.0.39) calls fmi2FreeFMUstate: the last test
//! replays fmusim's save and restore calls and checks that a run saved at 1 s and resumed to
//! 2 s equals one run to 2 s.

use std::ffi::{c_char, c_void};

use super::calling_sequence::drive;
use super::checks::{self, Failures};
use super::description::{Causality, Kind};
use super::fmu::{self, ERROR, Instance, OK, WARNING, fmi2FMUstate, fmi2Status};
use super::standard::State;

/// One anonymous page of memory, unmapped on drop.
struct Page(*mut c_void);

const PAGE: usize = 4096;

impl Page {
    /// A page that holds `value` in its first word, then gets the protection `prot`.
    fn holding(value: fmi2FMUstate, prot: i32) -> Page {
        // SAFETY: a fresh private anonymous mapping, written before its protection is lowered.
        unsafe {
            let p = libc::mmap(
                std::ptr::null_mut(),
                PAGE,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                -1,
                0,
            );
            assert_ne!(p, libc::MAP_FAILED, "mmap");
            p.cast::<fmi2FMUstate>().write(value);
            assert_eq!(libc::mprotect(p, PAGE, prot), 0, "mprotect");
            Page(p)
        }
    }

    fn slot(&self) -> *mut fmi2FMUstate {
        self.0.cast()
    }
}

impl Drop for Page {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `holding`.
        unsafe { libc::munmap(self.0, PAGE) };
    }
}

/// An address in a page that was mapped and then unmapped: nothing is there (until the next
/// mapping, so it is made right before use).
fn unmapped_address() -> *mut fmi2FMUstate {
    let page = Page::holding(std::ptr::null_mut(), libc::PROT_NONE);
    page.slot()
}

/// The three functions that take an `fmi2FMUstate*`, called with `slot`.
fn get(inst: &Instance<'_>, slot: *mut fmi2FMUstate) -> fmi2Status {
    unsafe { inst.lib().fmi2GetFMUstate(inst.c, slot) }
}

fn free(inst: &Instance<'_>, slot: *mut fmi2FMUstate) -> fmi2Status {
    unsafe { inst.lib().fmi2FreeFMUstate(inst.c, slot) }
}

fn deserialize(inst: &Instance<'_>, bytes: &[u8], slot: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        inst.lib().fmi2DeSerializeFMUstate(
            inst.c,
            bytes.as_ptr() as *const c_char,
            bytes.len(),
            slot,
        )
    }
}

/// A valid serialized state of `inst`.
fn state_bytes(inst: &Instance<'_>) -> Vec<u8> {
    let (s, mut st) = inst.get_state();
    assert_eq!(s, OK);
    let bytes = inst.serialize(st);
    assert_eq!(inst.free_state(&mut st), OK);
    inst.sink.take();
    bytes
}

type PointerCall = (
    &'static str,
    fn(&Instance<'_>, *mut fmi2FMUstate) -> fmi2Status,
);

fn pointer_calls() -> [PointerCall; 3] {
    [
        ("fmi2GetFMUstate", get),
        ("fmi2FreeFMUstate", free),
        ("fmi2DeSerializeFMUstate", |inst, slot| {
            let bytes = state_bytes(inst);
            deserialize(inst, &bytes, slot)
        }),
    ]
}

/// Every Real variable's value (all are readable in stepComplete).
fn all_reals(inst: &Instance<'_>) -> Vec<f64> {
    let vrs: Vec<u32> = inst.d().of_access(Kind::Real).map(|v| v.vr).collect();
    let (s, values) = inst.get_real(&vrs);
    assert_eq!(s, OK, "{}: fmi2GetReal of every Real", inst.fmu.id());
    values
}

/// Steps `n` communication steps of the default size from `t`, returning the new time.
fn steps(inst: &Instance<'_>, t: f64, n: usize) -> f64 {
    let h = inst.d().step_size;
    let mut t = t;
    for _ in 0..n {
        assert_eq!(inst.do_step(t, h), OK, "{}: fmi2DoStep", inst.fmu.id());
        t += h;
    }
    t
}

#[test]
fn pointers_to_unmapped_or_misaligned_memory_are_rejected() {
    let mut failures = Failures::default();
    let mut cases = 0;
    for fmu in fmu::all() {
        let mut aligned = [0u64; 2];
        let misaligned = (aligned.as_mut_ptr() as *mut u8).wrapping_add(1) as *mut fmi2FMUstate;
        let inaccessible = Page::holding(std::ptr::null_mut(), libc::PROT_NONE);
        for label in [
            "unmapped memory",
            "a PROT_NONE page",
            "a misaligned address",
        ] {
            for (function, call) in pointer_calls() {
                cases += 1;
                let inst = drive(fmu, State::StepComplete, "pointer").expect("initialized");
                let slot = match label {
                    // Made last, so that nothing gets mapped there before the call.
                    "unmapped memory" => unmapped_address(),
                    "a PROT_NONE page" => inaccessible.slot(),
                    _ => misaligned,
                };
                let status = call(&inst, slot);
                checks::expect_rejected(&mut failures, &inst, status, function, label);
            }
        }
    }
    failures.assert_none("unmapped and misaligned FMUstate pointers", cases);
}

#[test]
fn read_only_memory_is_read_never_written() {
    let mut failures = Failures::default();
    let mut cases = 0;
    for fmu in fmu::all() {
        // Holding null: Get and DeSerialize would have to write the new state's handle.
        for (function, call) in [pointer_calls()[0], pointer_calls()[2]] {
            cases += 1;
            let inst = drive(fmu, State::StepComplete, "read-only").expect("initialized");
            let page = Page::holding(std::ptr::null_mut(), libc::PROT_READ);
            let status = call(&inst, page.slot());
            checks::expect_rejected(&mut failures, &inst, status, function, "read-only null");
        }
        // Freeing null is a no-op, nothing is written.
        cases += 1;
        let inst = drive(fmu, State::StepComplete, "read-only").expect("initialized");
        let page = Page::holding(std::ptr::null_mut(), libc::PROT_READ);
        let status = free(&inst, page.slot());
        checks::expect_accepted(
            &mut failures,
            &inst,
            status,
            &[OK],
            "fmi2FreeFMUstate",
            "read-only null",
        );

        // Holding a live state: Get and DeSerialize overwrite the state, which needs no write
        // through the pointer.
        for (function, call) in [pointer_calls()[0], pointer_calls()[2]] {
            cases += 1;
            let inst = drive(fmu, State::StepComplete, "read-only").expect("initialized");
            let (_, mut st) = inst.get_state();
            let page = Page::holding(st, libc::PROT_READ);
            inst.sink.take();
            let status = call(&inst, page.slot());
            checks::expect_accepted(&mut failures, &inst, status, &[OK], function, "read-only");
            assert_eq!(inst.free_state(&mut st), OK);
        }
        // Free cannot null the importer's variable: refused, and the state stays live (it can
        // be set, which also leaves the error state, and freed properly).
        cases += 1;
        let inst = drive(fmu, State::StepComplete, "read-only").expect("initialized");
        let (_, mut st) = inst.get_state();
        let page = Page::holding(st, libc::PROT_READ);
        inst.sink.take();
        let status = free(&inst, page.slot());
        checks::expect_rejected(
            &mut failures,
            &inst,
            status,
            "fmi2FreeFMUstate",
            "read-only live state",
        );
        let set = inst.set_state(st);
        failures.check(set == OK, || {
            format!(
                "{}: the state whose free was refused is no longer live ({set})",
                fmu.id()
            )
        });
        let freed = inst.free_state(&mut st);
        failures.check(freed == OK && st.is_null(), || {
            format!(
                "{}: the state could not be freed afterwards ({freed})",
                fmu.id()
            )
        });
    }
    failures.assert_none("read-only FMUstate pointers", cases);
}

#[test]
fn pointers_into_freed_memory_do_not_crash() {
    let mut failures = Failures::default();
    let mut cases = 0;
    for fmu in fmu::all() {
        for (function, call) in pointer_calls() {
            cases += 1;
            let inst = drive(fmu, State::StepComplete, "freed").expect("initialized");
            // A freed heap block: still mapped, holding the allocator's bookkeeping. The FMU
            // cannot tell it from a live variable; all it must do is not crash. (With glibc's
            // safe-linking the first word is never null, so the FMU reads a non-state and
            // refuses.)
            let slot = Box::into_raw(Box::new(std::ptr::null_mut::<c_void>()));
            // SAFETY: allocated just above, freed once.
            drop(unsafe { Box::from_raw(slot) });
            let status = call(&inst, slot);
            if status == ERROR {
                checks::expect_rejected(&mut failures, &inst, status, function, "freed memory");
            } else {
                checks::expect_accepted(
                    &mut failures,
                    &inst,
                    status,
                    &[OK],
                    function,
                    "freed memory",
                );
            }
        }
    }
    failures.assert_none("FMUstate pointers into freed memory", cases);
}

/// The call returned fmi2OK (fmusim stops at any status above it) and logged a warning that
/// names the function and the by-value use.
fn expect_warning(
    failures: &mut Failures,
    inst: &Instance<'_>,
    status: fmi2Status,
    function: &str,
) {
    let records = inst.sink.take();
    let warned = records.iter().any(|r| {
        r.status == WARNING
            && r.message
                .as_deref()
                .is_some_and(|m| m.contains(function) && m.contains("by value"))
    });
    failures.check(status == OK && warned, || {
        format!(
            "{}: {function} with a state passed by value returned {status}, log {:?}",
            inst.fmu.id(),
            records
                .iter()
                .map(|r| r.message.clone())
                .collect::<Vec<_>>()
        )
    });
}

#[test]
fn a_live_state_passed_by_value_is_used_with_a_warning() {
    let mut failures = Failures::default();
    let mut cases = 0;
    for fmu in fmu::all() {
        let id = fmu.id();
        // fmi2GetFMUstate(c, s): s now holds the instance's state of that moment.
        cases += 1;
        let inst = drive(fmu, State::StepComplete, "by-value").expect("initialized");
        let (_, mut st) = inst.get_state();
        let t = steps(&inst, inst.d().start_time, 10);
        let at_t = all_reals(&inst);
        inst.sink.take();
        let status = get(&inst, st.cast());
        expect_warning(&mut failures, &inst, status, "fmi2GetFMUstate");
        steps(&inst, t, 10);
        assert_eq!(inst.set_state(st), OK);
        failures.check(all_reals(&inst) == at_t, || {
            format!("{id}: the state overwritten by value does not hold the values of then")
        });

        // fmi2DeSerializeFMUstate(c, bytes, n, s): s now holds the deserialized state.
        cases += 1;
        let bytes = state_bytes(&inst);
        let before = all_reals(&inst);
        steps(&inst, t, 10);
        inst.sink.take();
        let status = deserialize(&inst, &bytes, st.cast());
        expect_warning(&mut failures, &inst, status, "fmi2DeSerializeFMUstate");
        assert_eq!(inst.set_state(st), OK);
        failures.check(all_reals(&inst) == before, || {
            format!("{id}: the state deserialized by value does not hold the bytes' values")
        });

        // fmi2FreeFMUstate(c, s): s is freed; the importer's copy cannot be nulled.
        cases += 1;
        inst.sink.take();
        let status = free(&inst, st.cast());
        expect_warning(&mut failures, &inst, status, "fmi2FreeFMUstate");
        let set = inst.set_state(st);
        failures.check(set == ERROR, || {
            format!("{id}: the state freed by value can still be set ({set})")
        });
        inst.sink.take();
        st = std::ptr::null_mut();
        assert_eq!(inst.free_state(&mut st), OK);
    }
    failures.assert_none("live states passed by value", cases);
}

/// fmusim's communication points: `start + (n + 1) * interval`, and each step from the current
/// time to the next point (Reference-FMUs, `FMI2CSSimulation.c`).
struct FmusimClock {
    start: f64,
    interval: f64,
    n: usize,
    time: f64,
}

impl FmusimClock {
    fn new(start: f64, interval: f64) -> FmusimClock {
        FmusimClock {
            start,
            interval,
            n: 0,
            time: start,
        }
    }

    fn step(&mut self, inst: &Instance<'_>) {
        let next = self.start + (self.n + 1) as f64 * self.interval;
        assert_eq!(inst.do_step(self.time, next - self.time), OK);
        self.time = next;
        self.n += 1;
    }
}

/// The values an fmusim user passes with `--start-value` (re-applied after a restore, as
/// fmusim does): every Real input away from its start, so that the model moves.
fn apply_start_values(inst: &Instance<'_>) {
    let inputs: Vec<_> = inst
        .d()
        .variables
        .iter()
        .filter(|v| v.kind == Kind::Real && v.causality == Causality::Input)
        .collect();
    for (i, v) in inputs.iter().enumerate() {
        let mut x = v.real_start() + 0.25 * (i + 1) as f64;
        if let Some(max) = v.max {
            x = x.min(max);
        }
        if let Some(min) = v.min {
            x = x.max(min);
        }
        assert_eq!(inst.set_real(&[v.vr], &[x]), OK);
    }
}

/// fmusim's initialization without an initial state (start values in instantiated, as
/// `FMIApplyStartValues` runs before fmi2SetupExperiment; no stop time unless
/// `--set-stop-time`).
fn fmusim_initialize(inst: &Instance<'_>) {
    apply_start_values(inst);
    assert_eq!(inst.setup(), OK);
    assert_eq!(inst.enter_init(), OK);
    assert!(matches!(inst.exit_init(), OK | WARNING));
}

#[test]
fn fmusim_save_at_1_s_and_resume_to_2_s_equals_one_run_to_2_s() {
    for fmu in fmu::all() {
        let id = fmu.id();
        let h = fmu.description.step_size;
        let per_second = (1.0 / h).round() as usize;

        // One run to 2 s, every communication point recorded.
        let straight = fmu.try_instance("straight", false).expect("instance");
        fmusim_initialize(&straight);
        let mut clock = FmusimClock::new(0.0, h);
        let mut straight_values = Vec::new();
        for _ in 0..2 * per_second {
            clock.step(&straight);
            straight_values.push(all_reals(&straight));
        }

        // `fmusim --stop-time 1 --final-fmu-state-file F`: FMISaveFMUStateToFile.
        let saved = fmu.try_instance("save", false).expect("instance");
        fmusim_initialize(&saved);
        let mut clock = FmusimClock::new(0.0, h);
        for _ in 0..per_second {
            clock.step(&saved);
        }
        let file = unsafe {
            let lib = saved.lib();
            let mut state: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(lib.fmi2GetFMUstate(saved.c, &mut state), OK);
            let mut size = 0usize;
            assert_eq!(
                lib.fmi2SerializedFMUstateSize(saved.c, state, &mut size),
                OK
            );
            let mut bytes = vec![0u8; size];
            assert_eq!(
                lib.fmi2SerializeFMUstate(saved.c, state, bytes.as_mut_ptr().cast(), size),
                OK
            );
            // fmusim passes the state itself here.
            assert_eq!(lib.fmi2FreeFMUstate(saved.c, state.cast()), OK, "{id}");
            bytes
        };
        assert_eq!(saved.terminate(), OK);
        saved.free();

        // `fmusim --start-time 1 --stop-time 2 --initial-fmu-state-file F`:
        // FMIRestoreFMUStateFromFile right after fmi2Instantiate, then the start values,
        // then straight to fmi2DoStep (no initialization).
        let resumed = fmu.try_instance("resume", false).expect("instance");
        unsafe {
            let lib = resumed.lib();
            let mut state: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(
                lib.fmi2DeSerializeFMUstate(
                    resumed.c,
                    file.as_ptr().cast(),
                    file.len(),
                    &mut state
                ),
                OK,
                "{id}: fmi2DeSerializeFMUstate in instantiated"
            );
            assert_eq!(lib.fmi2SetFMUstate(resumed.c, state), OK, "{id}");
            assert_eq!(lib.fmi2FreeFMUstate(resumed.c, state.cast()), OK, "{id}");
        }
        apply_start_values(&resumed);
        let computed: Vec<bool> = resumed
            .d()
            .of_access(Kind::Real)
            .map(|v| resumed.d().is_computed_derivative(v))
            .collect();
        let mut clock = FmusimClock::new(1.0, h);
        for k in 0..per_second {
            clock.step(&resumed);
            let expected = &straight_values[per_second + k];
            let got = all_reals(&resumed);
            // The two runs reach the same times by different sums (1 + (k+1) h against
            // (1000 + k + 1) h), which may differ in the last bit; the step sizes then differ by
            // a few 1e-16 s and the values by as little. 1e-12 (relative, or absolute near 0)
            // is far below any physical difference and far above that rounding (measured: at
            // most 3e-15).
            // Derivative variables are functions of the compared states and inputs; near an
            // equilibrium they are small differences of large terms (the observer's gains,
            // up to 8e4), which amplify those last-bit differences beyond this tolerance
            // (measured: 6e-12 on der(pitch_hat) = 1.2e-3). They are left out here.
            for (i, (g, e)) in got.iter().zip(expected).enumerate() {
                if computed[i] {
                    continue;
                }
                let close = (g - e).abs() <= 1e-12 * e.abs().max(1.0);
                assert!(
                    close,
                    "{id}: at t = {} variable #{i}: resumed {g:e}, one run {e:e}",
                    clock.time
                );
            }
        }
    }
}
