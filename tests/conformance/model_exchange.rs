//! Model Exchange (FMI 2.0, chapter 3) for every FMU that declares `<ModelExchange>`: the state
//! machine of section 3.2.3 written down here from the standard (`TABLE`), every function called
//! in every reachable state with valid arguments, the arguments of the state-vector functions
//! (null and unmapped pointers, wrong nx and ni, NaN), event indicators (none) and FMU states
//! taken in Continuous-Time Mode. An FMU that does not declare Model Exchange must refuse to be
//! instantiated for it (`hostile.rs`).

use super::checks::{self, Failures};
use super::description::{Causality, Kind};
use super::fmu::{self, ERROR, Fmu, Instance, MODEL_EXCHANGE, OK, WARNING, fmi2Status};

/// The states of the Model Exchange table that the API can reach (Fatal needs an internal
/// failure), in the column order of `TABLE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
}

const COLUMNS: [State; 6] = [
    State::Instantiated,
    State::InitializationMode,
    State::EventMode,
    State::ContinuousTimeMode,
    State::Terminated,
    State::Error,
];

/// The functions called in the matrix: the common ones, the Model Exchange ones, and two of
/// Co-Simulation (never allowed on a Model Exchange instance).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum F {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    SetReal,
    GetFMUstate,
    SetFMUstate,
    GetDirectionalDerivative,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    DoStep,
    GetRealStatus,
}

/// Section 3.2.3, the table of allowed calls, columns as `COLUMNS`: `x` allowed, `.` not.
/// fmi2SetReal: an input (condition "causality = input" holds in all four modes). fmi2GetReal in
/// Initialization Mode: the FMUs read any variable there (a documented leniency of
/// standard.rs).
const TABLE: &[(F, &str)] = &[
    //                                          inst init evnt cont term err
    (F::SetDebugLogging, /*                   */ "xxxxxx"),
    (F::SetupExperiment, /*                   */ "x....."),
    (F::EnterInitializationMode, /*           */ "x....."),
    (F::ExitInitializationMode, /*            */ ".x...."),
    (F::Terminate, /*                         */ "..xx.."),
    (F::Reset, /*                             */ "xxxxxx"),
    (F::GetReal, /*                           */ ".xxxxx"),
    (F::SetReal, /*                           */ "xxxx.."),
    (F::GetFMUstate, /*                       */ "xxxxxx"),
    (F::SetFMUstate, /*                       */ "xxxxxx"),
    (F::GetDirectionalDerivative, /*          */ ".xxxxx"),
    (F::EnterEventMode, /*                    */ "..xx.."),
    (F::NewDiscreteStates, /*                 */ "..x..."),
    (F::EnterContinuousTimeMode, /*           */ "..x..."),
    (F::CompletedIntegratorStep, /*           */ "...x.."),
    (F::SetTime, /*                           */ "..xx.."),
    (F::SetContinuousStates, /*               */ "...x.."),
    (F::GetDerivatives, /*                    */ "..xxxx"),
    (F::GetEventIndicators, /*                */ ".xxxxx"),
    (F::GetContinuousStates, /*               */ ".xxxxx"),
    (F::GetNominalsOfContinuousStates, /*     */ "x.xxxx"),
    (F::DoStep, /*                            */ "......"),
    (F::GetRealStatus, /*                     */ "......"),
];

fn allowed(f: F, state: State) -> bool {
    let row = TABLE.iter().find(|(g, _)| *g == f).expect("row").1;
    let col = COLUMNS.iter().position(|s| *s == state).expect("column");
    row.as_bytes()[col] == b'x'
}

fn me_fmus() -> impl Iterator<Item = &'static Fmu> {
    fmu::all().iter().filter(|f| f.description.model_exchange)
}

fn me_instance<'a>(fmu: &'a Fmu, name: &str) -> Instance<'a> {
    fmu.try_instance_of(name, true, MODEL_EXCHANGE)
        .unwrap_or_else(|| panic!("{}: fmi2Instantiate(fmi2ModelExchange) failed", fmu.id()))
}

fn new_discrete_states(inst: &Instance<'_>) -> (fmi2Status, fmi::fmi2::binding::fmi2EventInfo) {
    let mut info = fmi::fmi2::binding::fmi2EventInfo {
        newDiscreteStatesNeeded: 1,
        terminateSimulation: 1,
        nominalsOfContinuousStatesChanged: 1,
        valuesOfContinuousStatesChanged: 1,
        nextEventTimeDefined: 1,
        nextEventTime: -1.0,
    };
    let s = unsafe { inst.lib().fmi2NewDiscreteStates(inst.c, &mut info) };
    (s, info)
}

/// A fresh Model Exchange instance in `state`.
fn drive<'a>(fmu: &'a Fmu, state: State, name: &str) -> Instance<'a> {
    let inst = me_instance(fmu, name);
    let lib = inst.lib();
    let at_least =
        |s: State| COLUMNS.iter().position(|c| *c == state) >= COLUMNS.iter().position(|c| *c == s);
    if state != State::Instantiated {
        assert_eq!(inst.setup(), OK);
        assert_eq!(inst.enter_init(), OK);
    }
    if at_least(State::EventMode) {
        let s = inst.exit_init();
        assert!(s == OK || s == WARNING, "{}: exit init {s}", fmu.id());
    }
    match state {
        State::ContinuousTimeMode => {
            assert_eq!(unsafe { lib.fmi2EnterContinuousTimeMode(inst.c) }, OK);
        }
        State::Terminated => assert_eq!(inst.terminate(), OK),
        State::Error => {
            // fmi2SetContinuousStates is not allowed in Event Mode.
            let x = vec![0.0; fmu.description.n_states];
            let s = unsafe { lib.fmi2SetContinuousStates(inst.c, x.as_ptr(), x.len()) };
            assert_eq!(s, ERROR);
        }
        _ => {}
    }
    inst.sink.take();
    inst
}

/// `f` on `inst` with valid arguments.
fn call(inst: &Instance<'_>, f: F) -> fmi2Status {
    let lib = inst.lib();
    let c = inst.c;
    let d = inst.d();
    let nx = d.n_states;
    let input = d
        .of_access(Kind::Real)
        .find(|v| v.causality == Causality::Input)
        .expect("a Real input");
    let output = d
        .of_access(Kind::Real)
        .find(|v| v.causality == Causality::Output)
        .expect("a Real output");
    let mut x = vec![0.0; nx.max(1)];
    unsafe {
        match f {
            F::SetDebugLogging => inst.set_debug_logging(true, &[]),
            F::SetupExperiment => inst.setup(),
            F::EnterInitializationMode => inst.enter_init(),
            F::ExitInitializationMode => inst.exit_init(),
            F::Terminate => inst.terminate(),
            F::Reset => inst.reset(),
            F::GetReal => inst.get_real(&[output.vr]).0,
            F::SetReal => inst.set_real(&[input.vr], &[input.real_start()]),
            F::GetFMUstate => {
                let (s, mut st) = inst.get_state();
                let records = inst.sink.take();
                let _ = inst.free_state(&mut st);
                inst.sink.take();
                inst.sink.put_back(records);
                s
            }
            F::SetFMUstate => {
                // A state taken in this same state (helper calls allowed in every state).
                let (s0, mut st) = inst.get_state();
                assert_eq!(s0, OK);
                inst.sink.take();
                let s = inst.set_state(st);
                let records = inst.sink.take();
                let _ = inst.free_state(&mut st);
                inst.sink.take();
                inst.sink.put_back(records);
                s
            }
            F::GetDirectionalDerivative => {
                let mut out = [0.0];
                lib.fmi2GetDirectionalDerivative(
                    c,
                    &output.vr,
                    1,
                    &input.vr,
                    1,
                    [1.0].as_ptr(),
                    out.as_mut_ptr(),
                )
            }
            F::EnterEventMode => lib.fmi2EnterEventMode(c),
            F::NewDiscreteStates => new_discrete_states(inst).0,
            F::EnterContinuousTimeMode => lib.fmi2EnterContinuousTimeMode(c),
            F::CompletedIntegratorStep => {
                let (mut event, mut stop) = (1, 1);
                lib.fmi2CompletedIntegratorStep(c, 1, &mut event, &mut stop)
            }
            F::SetTime => lib.fmi2SetTime(c, d.start_time + 0.5),
            F::SetContinuousStates => lib.fmi2SetContinuousStates(c, x.as_ptr(), nx),
            F::GetDerivatives => lib.fmi2GetDerivatives(c, x.as_mut_ptr(), nx),
            F::GetEventIndicators => lib.fmi2GetEventIndicators(c, std::ptr::null_mut(), 0),
            F::GetContinuousStates => lib.fmi2GetContinuousStates(c, x.as_mut_ptr(), nx),
            F::GetNominalsOfContinuousStates => {
                lib.fmi2GetNominalsOfContinuousStates(c, x.as_mut_ptr(), nx)
            }
            F::DoStep => inst.do_step(d.start_time, d.step_size),
            F::GetRealStatus => {
                let mut v = 0.0;
                lib.fmi2GetRealStatus(
                    c,
                    fmi::fmi2::binding::fmi2StatusKind_fmi2LastSuccessfulTime,
                    &mut v,
                )
            }
        }
    }
}

#[test]
fn model_exchange_matrix_of_every_function_in_every_state() {
    let mut failures = Failures::default();
    let mut cases = 0;
    for fmu in me_fmus() {
        for state in COLUMNS {
            for &(f, _) in TABLE {
                cases += 1;
                let name = format!("{}-me-{f:?}-{state:?}", fmu.id());
                let inst = drive(fmu, state, &name);
                let case = format!("fmi2{f:?} in {state:?}");
                let s = call(&inst, f);
                let function = format!("fmi2{f:?}");
                if allowed(f, state) {
                    checks::expect_accepted(
                        &mut failures,
                        &inst,
                        s,
                        &[OK, WARNING],
                        &function,
                        &case,
                    );
                } else {
                    checks::expect_rejected(&mut failures, &inst, s, &function, &case);
                    // The error state: fmi2Reset brings the instance back.
                    let r = inst.reset();
                    failures.check(r == OK, || {
                        format!("{}: {case}: fmi2Reset returned {r}", fmu.id())
                    });
                }
            }
        }
    }
    assert!(cases > 0, "no FMU declares Model Exchange");
    failures.assert_none("Model Exchange calling-sequence matrix", cases);
}

/// The transitions themselves: exit initialization enters Event Mode (fmi2SetContinuousStates
/// refused there, allowed after fmi2EnterContinuousTimeMode), fmi2NewDiscreteStates reports no
/// event, fmi2CompletedIntegratorStep asks for none, and a state set is read back.
#[test]
fn model_exchange_life_cycle() {
    let mut failures = Failures::default();
    for fmu in me_fmus() {
        let id = fmu.id();
        let inst = drive(fmu, State::EventMode, "me-life");
        let lib = inst.lib();
        let nx = fmu.description.n_states;
        let (s, info) = new_discrete_states(&inst);
        failures.check(
            s == OK
                && info.newDiscreteStatesNeeded == 0
                && info.terminateSimulation == 0
                && info.nominalsOfContinuousStatesChanged == 0
                && info.valuesOfContinuousStatesChanged == 0
                && info.nextEventTimeDefined == 0,
            || format!("{id}: fmi2NewDiscreteStates: {s}, {info:?}"),
        );
        unsafe {
            assert_eq!(lib.fmi2EnterContinuousTimeMode(inst.c), OK);
            let x: Vec<f64> = (0..nx).map(|i| 0.1 * (i as f64 + 1.0)).collect();
            assert_eq!(lib.fmi2SetTime(inst.c, 0.25), OK);
            assert_eq!(lib.fmi2SetContinuousStates(inst.c, x.as_ptr(), nx), OK);
            let mut back = vec![f64::NAN; nx];
            assert_eq!(
                lib.fmi2GetContinuousStates(inst.c, back.as_mut_ptr(), nx),
                OK
            );
            failures.check(back == x, || {
                format!("{id}: states read back {back:?}, set {x:?}")
            });
            let mut dx = vec![f64::NAN; nx];
            assert_eq!(lib.fmi2GetDerivatives(inst.c, dx.as_mut_ptr(), nx), OK);
            failures.check(dx.iter().all(|v| v.is_finite()), || {
                format!("{id}: derivatives {dx:?}")
            });
            let mut nominal = vec![0.0; nx];
            assert_eq!(
                lib.fmi2GetNominalsOfContinuousStates(inst.c, nominal.as_mut_ptr(), nx),
                OK
            );
            failures.check(nominal.iter().all(|v| *v > 0.0), || {
                format!("{id}: nominals {nominal:?}")
            });
            let (mut event, mut stop) = (1, 1);
            assert_eq!(
                lib.fmi2CompletedIntegratorStep(inst.c, 1, &mut event, &mut stop),
                OK
            );
            failures.check((event, stop) == (0, 0), || {
                format!("{id}: fmi2CompletedIntegratorStep asked for an event ({event}) or a stop ({stop})")
            });
            // The event indicators: there are none (numberOfEventIndicators = 0).
            assert_eq!(
                lib.fmi2GetEventIndicators(inst.c, std::ptr::null_mut(), 0),
                OK
            );
        }
        inst.sink.take();
    }
    failures.assert_none("Model Exchange life cycle", 1);
}

/// Hostile arguments of the state-vector functions, each on a fresh instance in
/// Continuous-Time Mode: rejected with one logged reason, the states unchanged.
#[test]
fn model_exchange_arguments_are_checked() {
    let mut failures = Failures::default();
    let mut cases = 0;
    let unmapped = std::ptr::without_provenance_mut::<f64>(0x10);
    for fmu in me_fmus() {
        let nx = fmu.description.n_states;
        let good = vec![0.0; nx + 1];
        let nan: Vec<f64> = (0..nx)
            .map(|i| if i == nx - 1 { f64::NAN } else { 0.0 })
            .collect();
        type Case = (
            &'static str,
            &'static str,
            Box<dyn Fn(&Instance<'_>) -> fmi2Status>,
        );
        let list: Vec<Case> = vec![
            (
                "x = null",
                "fmi2SetContinuousStates",
                Box::new(move |i| unsafe {
                    i.lib().fmi2SetContinuousStates(i.c, std::ptr::null(), nx)
                }),
            ),
            ("nx + 1", "fmi2SetContinuousStates", {
                let good = good.clone();
                Box::new(move |i| unsafe {
                    i.lib().fmi2SetContinuousStates(i.c, good.as_ptr(), nx + 1)
                })
            }),
            ("nx - 1", "fmi2SetContinuousStates", {
                let good = good.clone();
                Box::new(move |i| unsafe {
                    i.lib().fmi2SetContinuousStates(i.c, good.as_ptr(), nx - 1)
                })
            }),
            (
                "a NaN state",
                "fmi2SetContinuousStates",
                Box::new(move |i| unsafe {
                    i.lib().fmi2SetContinuousStates(i.c, nan.as_ptr(), nx)
                }),
            ),
            (
                "derivatives = null",
                "fmi2GetDerivatives",
                Box::new(move |i| unsafe {
                    i.lib().fmi2GetDerivatives(i.c, std::ptr::null_mut(), nx)
                }),
            ),
            (
                "wrong nx",
                "fmi2GetDerivatives",
                Box::new(move |i| unsafe {
                    let mut out = vec![0.0; nx + 1];
                    i.lib().fmi2GetDerivatives(i.c, out.as_mut_ptr(), nx + 1)
                }),
            ),
            (
                "x = null",
                "fmi2GetContinuousStates",
                Box::new(move |i| unsafe {
                    i.lib()
                        .fmi2GetContinuousStates(i.c, std::ptr::null_mut(), nx)
                }),
            ),
            (
                "wrong nx",
                "fmi2GetNominalsOfContinuousStates",
                Box::new(move |i| unsafe {
                    let mut out = vec![0.0; nx];
                    i.lib()
                        .fmi2GetNominalsOfContinuousStates(i.c, out.as_mut_ptr(), 0)
                }),
            ),
            (
                "ni = 1",
                "fmi2GetEventIndicators",
                Box::new(|i| unsafe {
                    let mut z = [0.0];
                    i.lib().fmi2GetEventIndicators(i.c, z.as_mut_ptr(), 1)
                }),
            ),
            (
                "time = NaN",
                "fmi2SetTime",
                Box::new(|i| unsafe { i.lib().fmi2SetTime(i.c, f64::NAN) }),
            ),
            (
                "eventInfo unmapped",
                "fmi2NewDiscreteStates",
                Box::new(move |i| unsafe {
                    // Only allowed in Event Mode: go there first.
                    assert_eq!(i.lib().fmi2EnterEventMode(i.c), OK);
                    i.sink.take();
                    i.lib().fmi2NewDiscreteStates(i.c, unmapped.cast())
                }),
            ),
            (
                "enterEventMode = null",
                "fmi2CompletedIntegratorStep",
                Box::new(|i| unsafe {
                    let mut stop = 0;
                    i.lib()
                        .fmi2CompletedIntegratorStep(i.c, 1, std::ptr::null_mut(), &mut stop)
                }),
            ),
            (
                "terminateSimulation unmapped",
                "fmi2CompletedIntegratorStep",
                Box::new(move |i| unsafe {
                    let mut event = 0;
                    i.lib()
                        .fmi2CompletedIntegratorStep(i.c, 1, &mut event, unmapped.cast())
                }),
            ),
        ];
        for (what, function, f) in &list {
            cases += 1;
            let inst = drive(
                fmu,
                State::ContinuousTimeMode,
                &format!("{}-me-hostile", fmu.id()),
            );
            let mut before = vec![f64::NAN; nx];
            unsafe {
                inst.lib()
                    .fmi2GetContinuousStates(inst.c, before.as_mut_ptr(), nx)
            };
            inst.sink.take();
            let s = f(&inst);
            let case = format!("{function} with {what}");
            checks::expect_rejected(&mut failures, &inst, s, function, &case);
            let mut after = vec![f64::NAN; nx];
            unsafe {
                inst.lib()
                    .fmi2GetContinuousStates(inst.c, after.as_mut_ptr(), nx)
            };
            failures.check(after == before, || {
                format!("{}: {case}: states changed", fmu.id())
            });
        }
    }
    failures.assert_none("Model Exchange arguments", cases);
}

/// An FMU state taken in Continuous-Time Mode restores the states and the mode (states may be
/// set right after), also through serialization; a Co-Simulation state is refused.
#[test]
fn fmu_states_in_model_exchange() {
    let mut failures = Failures::default();
    for fmu in me_fmus() {
        let id = fmu.id();
        let nx = fmu.description.n_states;
        let inst = drive(fmu, State::ContinuousTimeMode, "me-state");
        let lib = inst.lib();
        let x: Vec<f64> = (0..nx).map(|i| 0.05 * (i as f64 + 1.0)).collect();
        unsafe {
            assert_eq!(lib.fmi2SetContinuousStates(inst.c, x.as_ptr(), nx), OK);
            let (s, mut st) = inst.get_state();
            assert_eq!(s, OK);
            let bytes = inst.serialize(st);
            let other = vec![0.5; nx];
            assert_eq!(lib.fmi2SetContinuousStates(inst.c, other.as_ptr(), nx), OK);
            assert_eq!(lib.fmi2EnterEventMode(inst.c), OK);
            assert_eq!(inst.set_state(st), OK);
            let mut back = vec![f64::NAN; nx];
            assert_eq!(
                lib.fmi2GetContinuousStates(inst.c, back.as_mut_ptr(), nx),
                OK
            );
            failures.check(back == x, || {
                format!("{id}: restored states {back:?}, saved {x:?}")
            });
            let s = lib.fmi2SetContinuousStates(inst.c, other.as_ptr(), nx);
            failures.check(s == OK, || {
                format!("{id}: not in Continuous-Time Mode after restore: {s}")
            });
            let (s, mut copy) = inst.deserialize(&bytes);
            assert_eq!(s, OK);
            assert_eq!(inst.set_state(copy), OK);
            assert_eq!(
                lib.fmi2GetContinuousStates(inst.c, back.as_mut_ptr(), nx),
                OK
            );
            failures.check(back == x, || format!("{id}: deserialized states {back:?}"));
            inst.free_state(&mut st);
            inst.free_state(&mut copy);
            inst.sink.take();
            // A Co-Simulation state (in StepComplete) is not a Model Exchange state.
            let cs = fmu.instance("cs-donor");
            cs.initialize();
            let (s, mut cs_state) = cs.get_state();
            assert_eq!(s, OK);
            let cs_bytes = cs.serialize(cs_state);
            cs.free_state(&mut cs_state);
            let (s, _) = inst.deserialize(&cs_bytes);
            checks::expect_rejected(
                &mut failures,
                &inst,
                s,
                "fmi2DeSerializeFMUstate",
                "a Co-Simulation state",
            );
        }
    }
    failures.assert_none("FMU states in Model Exchange", 1);
}
