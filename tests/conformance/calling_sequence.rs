//! The calling-sequence matrix: every FMU is driven into every state of the Co-Simulation state
//! machine it can reach, every exported function is called there with valid arguments, and the
//! result is compared with the standard's table (`standard::TABLE`). Allowed calls must work;
//! calls the standard does not allow must return fmi2Error with one logged reason and leave the
//! instance in the error state, from which fmi2Reset recovers it.

use std::ffi::c_char;

use super::checks::{self, Failures};
use super::description::{Causality, Kind, Variable};
use super::fmu::{self, DISCARD, ERROR, Fmu, Instance, OK, WARNING, fmi2Status};
use super::forge;
use super::standard::{self, F, State};

/// The states a test can put an instance in, and how. stepInProgress needs an asynchronous
/// fmi2DoStep (canRunAsynchronuously = false here) and fatal an internal failure: neither can
/// be reached through the API, and the suite says so instead of pretending.
pub const REACHABLE: [State; 7] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::StepFailed,
    State::StepCanceled,
    State::Terminated,
    State::Error,
];

/// A fresh instance in `state`, or None if the FMU offers no way there. stepFailed and
/// stepCanceled are never entered by this FMU's own fmi2DoStep (it returns fmi2Error rather than
/// fmi2Discard, and it is synchronous); they are reached by restoring a serialized state that
/// carries them.
pub fn drive<'a>(fmu: &'a Fmu, state: State, name: &str) -> Option<Instance<'a>> {
    let inst = fmu.instance(name);
    let d = &fmu.description;
    match state {
        State::Instantiated => {}
        State::InitializationMode => {
            assert_eq!(inst.setup(), OK);
            assert_eq!(inst.enter_init(), OK);
        }
        State::StepComplete => inst.initialize(),
        State::Terminated => {
            inst.initialize();
            assert_eq!(inst.terminate(), OK);
        }
        State::Error => {
            inst.initialize();
            // A negative step size is an error in every state of the table.
            assert_eq!(inst.do_step(d.start_time, -1.0), ERROR);
        }
        State::StepFailed | State::StepCanceled => {
            inst.initialize();
            let (s, mut st) = inst.get_state();
            assert_eq!(s, OK);
            let bytes = inst.serialize(st);
            assert_eq!(inst.free_state(&mut st), OK);
            let code = if state == State::StepFailed {
                forge::STEP_FAILED
            } else {
                forge::STEP_CANCELED
            };
            let (s, mut forged) = inst.deserialize(&forge::with_calling_state(&bytes, code));
            if s != OK {
                return None;
            }
            let s = inst.set_state(forged);
            inst.free_state(&mut forged);
            if s != OK {
                return None;
            }
        }
        State::StartEnd | State::StepInProgress | State::Fatal => return None,
    }
    inst.sink.take();
    Some(inst)
}

/// Is the function usable at all, given the capability flags of the model description? Calling
/// a function of an undeclared capability is not allowed in any state.
fn capable(fmu: &Fmu, f: F) -> bool {
    let c = &fmu.description.capabilities;
    match f {
        F::GetFMUstate | F::SetFMUstate | F::FreeFMUstate => c.can_get_and_set_fmu_state,
        F::SerializedFMUstateSize | F::SerializeFMUstate | F::DeSerializeFMUstate => {
            c.can_get_and_set_fmu_state && c.can_serialize_fmu_state
        }
        F::GetDirectionalDerivative => c.provides_directional_derivative,
        F::SetRealInputDerivatives => c.can_interpolate_inputs,
        F::GetRealOutputDerivatives => c.max_output_derivative_order >= 1,
        F::CancelStep => c.can_run_asynchronuously,
        _ => true,
    }
}

/// The variable a getter uses in `state`: one the standard lets it read there if any.
fn read_target(fmu: &Fmu, access: Kind, state: State) -> Option<&Variable> {
    let mut vars = fmu.description.of_access(access);
    let all: Vec<&Variable> = vars.by_ref().collect();
    all.iter()
        .find(|v| standard::gettable(v, state))
        .or_else(|| all.iter().find(|v| v.causality == Causality::Output))
        .or(all.first())
        .copied()
}

/// The variable a setter uses in `state`: one the standard lets it set there if any; in a state
/// where no set is allowed, an input (the most settable kind of variable).
fn write_target(fmu: &Fmu, access: Kind, state: State) -> Option<&Variable> {
    let all: Vec<&Variable> = fmu.description.of_access(access).collect();
    if standard::allowed(F::SetReal, state) {
        all.into_iter().find(|v| standard::settable(v, state))
    } else {
        all.iter()
            .find(|v| v.causality == Causality::Input)
            .or(all.first())
            .copied()
    }
}

fn vrs(v: Option<&Variable>) -> Vec<u32> {
    v.map(|v| vec![v.vr]).unwrap_or_default()
}

/// Call `f` on `inst` (which is in `state`) with valid arguments. Helper calls that prepare
/// arguments (an FMU state for fmi2SetFMUstate, ...) are allowed in every reachable state and
/// their log is discarded, so that only `f` is judged.
fn call(inst: &Instance<'_>, f: F, state: State, donor: &[u8]) -> fmi2Status {
    let fmu = inst.fmu;
    let lib = inst.lib();
    let c = inst.c;
    let d = inst.d();
    let prepared_state = || {
        let (s, st) = inst.get_state();
        assert_eq!(s, OK, "{}: helper fmi2GetFMUstate in {state:?}", fmu.id());
        inst.sink.take();
        st
    };
    let release = |mut st| {
        // Cleanup after the call under test; its result is not what is being judged.
        let _ = inst.free_state(&mut st);
    };
    unsafe {
        match f {
            F::SetDebugLogging => inst.set_debug_logging(true, &[]),
            F::SetupExperiment => inst.setup(),
            F::EnterInitializationMode => inst.enter_init(),
            F::ExitInitializationMode => inst.exit_init(),
            F::Terminate => inst.terminate(),
            F::Reset => inst.reset(),
            F::DoStep => inst.do_step(d.start_time, d.step_size),
            F::GetReal => inst.get_real(&vrs(read_target(fmu, Kind::Real, state))).0,
            F::GetInteger => {
                inst.get_integer(&vrs(read_target(fmu, Kind::Integer, state)))
                    .0
            }
            F::GetBoolean => {
                inst.get_boolean(&vrs(read_target(fmu, Kind::Boolean, state)))
                    .0
            }
            F::GetString => {
                let v = vrs(read_target(fmu, Kind::String, state));
                let mut out: Vec<*const c_char> = vec![std::ptr::null(); v.len().max(1)];
                lib.fmi2GetString(c, v.as_ptr(), v.len(), out.as_mut_ptr())
            }
            F::SetReal => {
                let v = write_target(fmu, Kind::Real, state);
                let values: Vec<f64> = v.iter().map(|v| v.real_start()).collect();
                inst.set_real(&vrs(v), &values)
            }
            F::SetInteger => {
                let v = write_target(fmu, Kind::Integer, state);
                let values: Vec<i32> = v.iter().map(|v| v.integer_start()).collect();
                inst.set_integer(&vrs(v), &values)
            }
            F::SetBoolean => {
                let v = write_target(fmu, Kind::Boolean, state);
                let values: Vec<i32> = v.iter().map(|v| i32::from(v.boolean_start())).collect();
                inst.set_boolean(&vrs(v), &values)
            }
            F::SetString => {
                let v = vrs(write_target(fmu, Kind::String, state));
                let values: Vec<*const c_char> = v.iter().map(|_| c"".as_ptr()).collect();
                let values = if values.is_empty() {
                    vec![c"".as_ptr()]
                } else {
                    values
                };
                lib.fmi2SetString(c, v.as_ptr(), v.len(), values.as_ptr())
            }
            F::GetFMUstate => {
                let (s, st) = inst.get_state();
                let records = inst.sink.take();
                release(st);
                inst.sink.take();
                // Put the records of the call under test back for judgement.
                restore(inst, records);
                s
            }
            F::SetFMUstate => {
                let st = prepared_state();
                let s = inst.set_state(st);
                let records = inst.sink.take();
                release(st);
                inst.sink.take();
                restore(inst, records);
                s
            }
            F::FreeFMUstate => {
                let mut st = prepared_state();
                inst.free_state(&mut st)
            }
            F::SerializedFMUstateSize => {
                let st = prepared_state();
                let mut size = 0usize;
                let s = lib.fmi2SerializedFMUstateSize(c, st, &mut size);
                let records = inst.sink.take();
                release(st);
                inst.sink.take();
                restore(inst, records);
                s
            }
            F::SerializeFMUstate => {
                let st = prepared_state();
                let mut size = 0usize;
                let s0 = lib.fmi2SerializedFMUstateSize(c, st, &mut size);
                assert_eq!(s0, OK, "{}: helper fmi2SerializedFMUstateSize", fmu.id());
                inst.sink.take();
                let mut buf = vec![0u8; size];
                let s = lib.fmi2SerializeFMUstate(c, st, buf.as_mut_ptr() as *mut c_char, size);
                let records = inst.sink.take();
                release(st);
                inst.sink.take();
                restore(inst, records);
                s
            }
            F::DeSerializeFMUstate => {
                let (s, st) = inst.deserialize(donor);
                let records = inst.sink.take();
                if !st.is_null() {
                    release(st);
                }
                inst.sink.take();
                restore(inst, records);
                s
            }
            F::GetDirectionalDerivative => {
                // An output with respect to an input (the standard's unknowns and knowns).
                let unknown: Vec<u32> = d
                    .of_access(Kind::Real)
                    .filter(|v| v.causality == Causality::Output)
                    .map(|v| v.vr)
                    .take(1)
                    .collect();
                let known: Vec<u32> = d
                    .of_access(Kind::Real)
                    .filter(|v| v.causality == Causality::Input)
                    .map(|v| v.vr)
                    .take(1)
                    .collect();
                let dv_known = vec![1.0; known.len()];
                let mut dv_unknown = vec![0.0; unknown.len()];
                lib.fmi2GetDirectionalDerivative(
                    c,
                    unknown.as_ptr(),
                    unknown.len(),
                    known.as_ptr(),
                    known.len(),
                    dv_known.as_ptr(),
                    dv_unknown.as_mut_ptr(),
                )
            }
            F::SetRealInputDerivatives => {
                let v: Vec<u32> = d
                    .of_access(Kind::Real)
                    .filter(|v| v.causality == Causality::Input)
                    .map(|v| v.vr)
                    .take(1)
                    .collect();
                let order = vec![1; v.len()];
                let value = vec![0.0; v.len()];
                lib.fmi2SetRealInputDerivatives(
                    c,
                    v.as_ptr(),
                    v.len(),
                    order.as_ptr(),
                    value.as_ptr(),
                )
            }
            F::GetRealOutputDerivatives => {
                let v: Vec<u32> = d
                    .of_access(Kind::Real)
                    .filter(|v| v.causality == Causality::Output)
                    .map(|v| v.vr)
                    .take(1)
                    .collect();
                let order = vec![1; v.len()];
                let mut value = vec![0.0; v.len()];
                lib.fmi2GetRealOutputDerivatives(
                    c,
                    v.as_ptr(),
                    v.len(),
                    order.as_ptr(),
                    value.as_mut_ptr(),
                )
            }
            F::CancelStep => lib.fmi2CancelStep(c),
            F::GetStatus => {
                let mut v = 0;
                lib.fmi2GetStatus(
                    c,
                    fmi::fmi2::binding::fmi2StatusKind_fmi2DoStepStatus,
                    &mut v,
                )
            }
            F::GetRealStatus => {
                let mut v = 0.0;
                lib.fmi2GetRealStatus(
                    c,
                    fmi::fmi2::binding::fmi2StatusKind_fmi2LastSuccessfulTime,
                    &mut v,
                )
            }
            F::GetIntegerStatus => {
                let mut v = 0;
                lib.fmi2GetIntegerStatus(
                    c,
                    fmi::fmi2::binding::fmi2StatusKind_fmi2DoStepStatus,
                    &mut v,
                )
            }
            F::GetBooleanStatus => {
                let mut v = 0;
                lib.fmi2GetBooleanStatus(
                    c,
                    fmi::fmi2::binding::fmi2StatusKind_fmi2Terminated,
                    &mut v,
                )
            }
            F::GetStringStatus => {
                let mut v: *const c_char = std::ptr::null();
                lib.fmi2GetStringStatus(
                    c,
                    fmi::fmi2::binding::fmi2StatusKind_fmi2PendingStatus,
                    &mut v,
                )
            }
            F::GetTypesPlatform | F::GetVersion | F::Instantiate | F::FreeInstance => {
                unreachable!("{f:?} takes no instance in a state")
            }
        }
    }
}

/// Re-inject log records taken while cleaning up, so that only the call under test is judged.
fn restore(inst: &Instance<'_>, records: Vec<super::log_sink::Record>) {
    inst.sink.put_back(records);
}

/// The functions of the matrix: every function of the table that takes an instance.
const FUNCTIONS: [F; 31] = [
    F::SetDebugLogging,
    F::SetupExperiment,
    F::EnterInitializationMode,
    F::ExitInitializationMode,
    F::Terminate,
    F::Reset,
    F::GetReal,
    F::GetInteger,
    F::GetBoolean,
    F::GetString,
    F::SetReal,
    F::SetInteger,
    F::SetBoolean,
    F::SetString,
    F::GetFMUstate,
    F::SetFMUstate,
    F::FreeFMUstate,
    F::SerializedFMUstateSize,
    F::SerializeFMUstate,
    F::DeSerializeFMUstate,
    F::GetDirectionalDerivative,
    F::SetRealInputDerivatives,
    F::GetRealOutputDerivatives,
    F::DoStep,
    F::CancelStep,
    F::GetStatus,
    F::GetRealStatus,
    F::GetIntegerStatus,
    F::GetBooleanStatus,
    F::GetStringStatus,
    F::FreeInstance,
];

pub fn c_name(f: F) -> String {
    format!("fmi2{f:?}")
}

/// A serialized state of a fresh instance, for the fmi2DeSerializeFMUstate cases.
fn donor_state(fmu: &Fmu) -> Vec<u8> {
    let inst = fmu.instance("donor");
    let (s, mut st) = inst.get_state();
    assert_eq!(s, OK);
    let bytes = inst.serialize(st);
    inst.free_state(&mut st);
    bytes
}

#[test]
fn matrix_of_every_function_in_every_state() {
    let mut failures = Failures::default();
    let mut cases = 0;
    for fmu in fmu::all() {
        let donor = donor_state(fmu);
        for state in REACHABLE {
            if drive(fmu, state, "probe").is_none() {
                eprintln!("{}: state {state:?} is not reachable: skipped", fmu.id());
                continue;
            }
            for f in FUNCTIONS {
                cases += 1;
                let case = format!("{} in {state:?}", c_name(f));
                let name = format!("{}-{f:?}-{state:?}", fmu.id());
                let inst = drive(fmu, state, &name).expect("reachable");
                if f == F::FreeInstance {
                    // Allowed in every reachable state; returns nothing. Not crashing (and not
                    // leaking, see tests/valgrind) is the check.
                    inst.free();
                    continue;
                }
                let status = call(&inst, f, state, &donor);
                let expect_ok = standard::allowed(f, state) && capable(fmu, f);
                if expect_ok {
                    let accepted: &[fmi2Status] = match f {
                        // "fmi2Discard if the slave cannot provide the requested status".
                        F::GetStatus
                        | F::GetRealStatus
                        | F::GetIntegerStatus
                        | F::GetBooleanStatus
                        | F::GetStringStatus => &[OK, WARNING, DISCARD],
                        _ => &[OK, WARNING],
                    };
                    checks::expect_accepted(
                        &mut failures,
                        &inst,
                        status,
                        accepted,
                        &c_name(f),
                        &case,
                    );
                } else {
                    let before = failures.count();
                    checks::expect_rejected(&mut failures, &inst, status, &c_name(f), &case);
                    if failures.count() == before {
                        checks::expect_error_state_then_recover(&mut failures, &inst, &case);
                    }
                }
            }
        }
    }
    failures.assert_none("calling-sequence matrix", cases);
}

#[test]
fn unreachable_states_are_the_ones_the_standard_reserves_for_async_and_fatal() {
    for fmu in fmu::all() {
        // stepInProgress exists only for an asynchronous fmi2DoStep.
        assert!(
            !fmu.description.capabilities.can_run_asynchronuously,
            "{}: canRunAsynchronuously=true: the matrix must cover stepInProgress",
            fmu.id()
        );
        for state in REACHABLE {
            assert!(
                drive(fmu, state, "reach").is_some(),
                "{}: cannot reach {state:?}",
                fmu.id()
            );
        }
    }
}

#[test]
fn version_functions_answer_without_an_instance() {
    for fmu in fmu::all() {
        let platform = unsafe { std::ffi::CStr::from_ptr(fmu.lib.fmi2GetTypesPlatform()) };
        let version = unsafe { std::ffi::CStr::from_ptr(fmu.lib.fmi2GetVersion()) };
        assert_eq!(platform.to_str(), Ok("default"), "{}", fmu.id());
        assert_eq!(version.to_str(), Ok("2.0"), "{}", fmu.id());
        assert_eq!(fmu.description.fmi_version, "2.0");
    }
}

fn set_start(inst: &Instance<'_>, v: &Variable) -> fmi2Status {
    match v.access() {
        Kind::Real => inst.set_real(&[v.vr], &[v.real_start()]),
        Kind::Integer => inst.set_integer(&[v.vr], &[v.integer_start()]),
        Kind::Boolean => inst.set_boolean(&[v.vr], &[i32::from(v.boolean_start())]),
        _ => unreachable!("no String variables are set"),
    }
}

fn get_one(inst: &Instance<'_>, v: &Variable) -> fmi2Status {
    match v.access() {
        Kind::Real => inst.get_real(&[v.vr]).0,
        Kind::Integer => inst.get_integer(&[v.vr]).0,
        Kind::Boolean => inst.get_boolean(&[v.vr]).0,
        _ => unreachable!("no String variables"),
    }
}

/// Conditions 1, 3 and 6 of the table, variable by variable: which variables may be set in
/// which state. Includes "a fixed parameter after initialisation" and outputs in every state.
#[test]
fn every_variable_is_settable_exactly_where_the_standard_says() {
    let mut failures = Failures::default();
    let mut cases = 0;
    let states = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::Terminated,
        State::Error,
    ];
    for fmu in fmu::all() {
        for v in fmu
            .description
            .variables
            .iter()
            .filter(|v| v.kind != Kind::String)
        {
            for state in states {
                cases += 1;
                let inst = drive(fmu, state, &format!("set-{}", v.name)).expect("reachable");
                let case = format!(
                    "set {} ({:?} {:?}) in {state:?}",
                    v.name, v.causality, v.variability
                );
                let status = set_start(&inst, v);
                let function = match v.access() {
                    Kind::Real => "fmi2SetReal",
                    Kind::Integer => "fmi2SetInteger",
                    _ => "fmi2SetBoolean",
                };
                if standard::settable(v, state) || standard::documented_leniency(true, v, state) {
                    checks::expect_accepted(&mut failures, &inst, status, &[OK], function, &case);
                } else {
                    checks::expect_rejected(&mut failures, &inst, status, function, &case);
                }
            }
        }
    }
    failures.assert_none("settable variables", cases);
}

/// Condition 2 and the rest of the fmi2Get rows, variable by variable.
#[test]
fn every_variable_is_readable_exactly_where_the_standard_says() {
    let mut failures = Failures::default();
    let mut cases = 0;
    for fmu in fmu::all() {
        for v in fmu
            .description
            .variables
            .iter()
            .filter(|v| v.kind != Kind::String)
        {
            for state in REACHABLE {
                cases += 1;
                let Some(inst) = drive(fmu, state, &format!("get-{}", v.name)) else {
                    continue;
                };
                let case = format!("get {} in {state:?}", v.name);
                let status = get_one(&inst, v);
                let function = match v.access() {
                    Kind::Real => "fmi2GetReal",
                    Kind::Integer => "fmi2GetInteger",
                    _ => "fmi2GetBoolean",
                };
                if standard::gettable(v, state) || standard::documented_leniency(false, v, state) {
                    checks::expect_accepted(&mut failures, &inst, status, &[OK], function, &case);
                } else {
                    checks::expect_rejected(&mut failures, &inst, status, function, &case);
                }
            }
        }
    }
    failures.assert_none("readable variables", cases);
}
