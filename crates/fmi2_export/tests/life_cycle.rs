//! The export layer on its own, through the C functions `export_fmi2!` generates for the toy
//! model of `tests/toy` (x' = u - a x by Euler substeps of 0.125): a run against the closed
//! form of the recursion, the error paths and their states, FMU states and their handles, a
//! panic inside the model, and the same for Model Exchange (the importer integrating the
//! derivatives, the ME state machine, the state vector's arguments, directional derivatives). (The packaged FMUs are tested by the conformance suite in `tests/`
//! at the workspace root.)

mod toy;

use std::ffi::{CString, c_void};
use std::sync::{Mutex, Once};

use fmi::fmi2::binding as b;
use fmi2_export::types::*;

fmi2_export::export_fmi2!(toy::Toy);

static RECORDS: Mutex<Vec<(String, String)>> = Mutex::new(Vec::new());
static INSTALL: Once = Once::new();

/// The fmi crate's logger shim forwards each message to the `log` crate with the instance
/// name as the target.
struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata<'_>) -> bool {
        true
    }
    fn log(&self, record: &log::Record<'_>) {
        RECORDS
            .lock()
            .unwrap()
            .push((record.target().to_string(), record.args().to_string()));
    }
    fn flush(&self) {}
}

fn messages(instance: &str) -> Vec<String> {
    RECORDS
        .lock()
        .unwrap()
        .iter()
        .filter(|(i, _)| i == instance)
        .map(|(_, m)| m.clone())
        .collect()
}

fn callbacks() -> fmi2CallbackFunctions {
    INSTALL.call_once(|| {
        log::set_boxed_logger(Box::new(Capture)).unwrap();
        log::set_max_level(log::LevelFilter::Trace);
    });
    fmi2CallbackFunctions {
        logger: Some(b::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

fn instantiate(name: &str, guid: &str) -> fmi2Component {
    instantiate_as(name, guid, FMI2_CO_SIMULATION)
}

fn instantiate_as(name: &str, guid: &str, fmu_type: fmi2Type) -> fmi2Component {
    let functions = Box::leak(Box::new(callbacks()));
    let name = CString::new(name).unwrap();
    let guid = CString::new(guid).unwrap();
    unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmu_type,
            guid.as_ptr(),
            std::ptr::null(),
            functions,
            FMI2_FALSE,
            FMI2_TRUE,
        )
    }
}

fn set_real(c: fmi2Component, vr: &[u32], v: &[f64]) -> fmi2Status {
    unsafe { fmi2SetReal(c, vr.as_ptr(), vr.len(), v.as_ptr()) }
}

fn get_real(c: fmi2Component, vr: u32) -> (fmi2Status, f64) {
    let mut v = f64::NAN;
    let status = unsafe { fmi2GetReal(c, &vr, 1, &mut v) };
    (status, v)
}

fn initialize(c: fmi2Component, a: f64) {
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(set_real(c, &[toy::A], &[a]), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    }
}

/// x_k+1 = x_k + dt (u - a x_k) with dt = 0.125: x_k = (u / a) (1 - (1 - a dt)^k), and the
/// communication steps of 0.5 s are four substeps each.
#[test]
fn a_run_follows_the_closed_form_of_the_model() {
    let c = instantiate("run", toy::GUID);
    assert!(!c.is_null());
    let (a, u) = (0.5, 2.0);
    initialize(c, a);
    assert_eq!(set_real(c, &[toy::U], &[u]), FMI2_OK);
    for k in 1..=20 {
        assert_eq!(
            unsafe { fmi2DoStep(c, 0.5 * (k - 1) as f64, 0.5, 1) },
            FMI2_OK
        );
        let (status, x) = get_real(c, toy::X);
        assert_eq!(status, FMI2_OK);
        let expected = u / a * (1.0 - (1.0 - a * toy::DT).powi(4 * k));
        assert!((x - expected).abs() < 1e-14, "step {k}: {x} vs {expected}");
    }
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn a_foreign_guid_is_refused_with_a_reason() {
    let c = instantiate("guid", "{not-the-toy}");
    assert!(c.is_null());
    let logged = messages("guid");
    assert!(
        logged
            .iter()
            .any(|m| m.contains("{not-the-toy}") && m.contains(toy::GUID)),
        "{logged:?}"
    );
}

/// A refused call enters the Error state, where only reading, restoring, reset and free are
/// allowed; fmi2Reset brings the instance back.
#[test]
fn errors_enter_the_error_state_until_reset() {
    let c = instantiate("errors", toy::GUID);
    // A set call is checked as a whole: the valid first value is not written either.
    assert_eq!(set_real(c, &[toy::X0, toy::A], &[3.0, -1.0]), FMI2_ERROR);
    assert!(
        messages("errors")
            .iter()
            .any(|m| m.contains("a = -1 is below its minimum 0"))
    );
    assert_eq!(unsafe { fmi2EnterInitializationMode(c) }, FMI2_ERROR);
    assert!(
        messages("errors")
            .iter()
            .any(|m| m.contains("illegal call sequence"))
    );
    assert_eq!(unsafe { fmi2Reset(c) }, FMI2_OK);
    initialize(c, 1.0);
    // x0 kept its start value 0: the rejected call wrote nothing.
    assert_eq!(get_real(c, toy::X), (FMI2_OK, 0.0));
    // An Enumeration accepts its items only.
    let mode = [toy::MODE];
    assert_eq!(unsafe { fmi2Reset(c) }, FMI2_OK);
    assert_eq!(
        unsafe { fmi2SetInteger(c, mode.as_ptr(), 1, &3) },
        FMI2_ERROR
    );
    assert!(messages("errors").iter().any(|m| m.contains("not an item")));
    assert_eq!(unsafe { fmi2Reset(c) }, FMI2_OK);
    assert_eq!(unsafe { fmi2SetInteger(c, mode.as_ptr(), 1, &2) }, FMI2_OK);
    unsafe { fmi2FreeInstance(c) };
    // A freed instance is not an instance any more: an error, not a crash.
    assert_eq!(unsafe { fmi2Reset(c) }, FMI2_ERROR);
}

#[test]
fn model_warnings_make_initialization_return_a_warning() {
    let c = instantiate("warning", toy::GUID);
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(set_real(c, &[toy::A], &[0.0]), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_WARNING);
        fmi2FreeInstance(c);
    }
    assert!(
        messages("warning")
            .iter()
            .any(|m| m.contains("x integrates u"))
    );
}

/// FMU states restore the run bit for bit, serialize and deserialize, and a freed handle is
/// refused.
#[test]
fn fmu_states_round_trip_and_freed_handles_are_refused() {
    let c = instantiate("states", toy::GUID);
    initialize(c, 0.5);
    assert_eq!(set_real(c, &[toy::U], &[1.0]), FMI2_OK);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.5, 1), FMI2_OK);
        assert_eq!(fmi2GetFMUstate(c, &mut state), FMI2_OK);
        assert!(!state.is_null() && state.addr() % 2 == 1);
        assert_eq!(fmi2DoStep(c, 0.5, 0.5, 1), FMI2_OK);
        let after = get_real(c, toy::X).1;
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(c, state, &mut size), FMI2_OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr().cast(), size),
            FMI2_OK
        );
        assert_eq!(fmi2SetFMUstate(c, state), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.5, 0.5, 1), FMI2_OK);
        assert_eq!(get_real(c, toy::X).1, after);
        let mut copy: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), size, &mut copy),
            FMI2_OK
        );
        assert_ne!(copy, state);
        let stale = state;
        assert_eq!(fmi2FreeFMUstate(c, &mut state), FMI2_OK);
        assert!(state.is_null());
        assert_eq!(fmi2SetFMUstate(c, stale), FMI2_ERROR);
        assert!(
            messages("states")
                .iter()
                .any(|m| m.contains("not a live state"))
        );
        // The Error state allows restoring a live state, which recovers the instance.
        assert_eq!(fmi2SetFMUstate(c, copy), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.5, 0.5, 1), FMI2_OK);
        assert_eq!(get_real(c, toy::X).1, after);
        // A damaged buffer is refused with the reason.
        bytes[20] ^= 0xff;
        let mut other: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), size, &mut other),
            FMI2_ERROR
        );
        assert!(messages("states").iter().any(|m| m.contains("checksum")));
        fmi2FreeInstance(c);
    }
}

/// A panic inside the model is caught at the C boundary: fmi2Fatal, and from then on only
/// fmi2FreeInstance.
#[test]
fn a_panic_is_fatal_and_leaves_only_free_instance() {
    let c = instantiate("panic", toy::GUID);
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(set_real(c, &[toy::PANIC_AT], &[0.5]), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.5, 1), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.5, 0.5, 1), FMI2_FATAL);
        assert!(
            messages("panic")
                .iter()
                .any(|m| m.contains("the toy panics at t = 0.5"))
        );
        assert_eq!(get_real(c, toy::X).0, FMI2_ERROR);
        assert_eq!(fmi2Reset(c), FMI2_ERROR);
        fmi2FreeInstance(c);
    }
}

/// Handles are tokens: a made-up pointer, even one into unmapped memory, is refused.
#[test]
fn made_up_instance_pointers_are_refused() {
    let bogus: fmi2Component = std::ptr::without_provenance_mut::<c_void>(0x10);
    assert_eq!(unsafe { fmi2Terminate(bogus) }, FMI2_ERROR);
    assert_eq!(
        unsafe { fmi2DoStep(std::ptr::null_mut(), 0.0, 1.0, 1) },
        FMI2_ERROR
    );
}

// ------------------------------------------------------------------------------------------
// Model Exchange
// ------------------------------------------------------------------------------------------

fn initialize_me(name: &str, a: f64, u: f64) -> fmi2Component {
    let c = instantiate_as(name, toy::GUID, FMI2_MODEL_EXCHANGE);
    assert!(!c.is_null());
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(set_real(c, &[toy::A, toy::U], &[a, u]), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    }
    c
}

fn event_iteration_and_continuous_mode(c: fmi2Component) {
    let mut info = fmi2EventInfo {
        newDiscreteStatesNeeded: FMI2_TRUE,
        nextEventTimeDefined: FMI2_TRUE,
        ..Default::default()
    };
    unsafe {
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), FMI2_OK);
        assert_eq!(info, fmi2EventInfo::default());
        assert_eq!(fmi2EnterContinuousTimeMode(c), FMI2_OK);
    }
}

/// The importer integrates: forward Euler with dt = 0.125 over the derivatives the FMU gives
/// is the toy's own recursion, so the closed form x_k = (u/a)(1 - (1 - a dt)^k) holds.
#[test]
fn model_exchange_run_follows_the_closed_form() {
    let (a, u) = (0.5, 2.0);
    let c = initialize_me("me-run", a, u);
    event_iteration_and_continuous_mode(c);
    let mut x = [0.0];
    unsafe {
        assert_eq!(fmi2GetContinuousStates(c, x.as_mut_ptr(), 1), FMI2_OK);
        let mut nominal = [0.0];
        assert_eq!(
            fmi2GetNominalsOfContinuousStates(c, nominal.as_mut_ptr(), 1),
            FMI2_OK
        );
        assert_eq!(nominal, [2.0]);
        assert_eq!(fmi2GetEventIndicators(c, std::ptr::null_mut(), 0), FMI2_OK);
        for k in 1..=40 {
            let mut dx = [f64::NAN];
            assert_eq!(fmi2GetDerivatives(c, dx.as_mut_ptr(), 1), FMI2_OK);
            // The derivative variable reads the same.
            assert_eq!(get_real(c, toy::XDOT), (FMI2_OK, dx[0]));
            x[0] += toy::DT * dx[0];
            assert_eq!(fmi2SetTime(c, k as f64 * toy::DT), FMI2_OK);
            assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), 1), FMI2_OK);
            let (mut event, mut stop) = (FMI2_TRUE, FMI2_TRUE);
            assert_eq!(
                fmi2CompletedIntegratorStep(c, FMI2_TRUE, &mut event, &mut stop),
                FMI2_OK
            );
            assert_eq!((event, stop), (FMI2_FALSE, FMI2_FALSE));
            let expected = u / a * (1.0 - (1.0 - a * toy::DT).powi(k));
            assert!((get_real(c, toy::X).1 - expected).abs() < 1e-14);
        }
        // An input change while integrating is allowed (continuous input), then an event.
        assert_eq!(set_real(c, &[toy::U], &[1.0]), FMI2_OK);
        assert_eq!(fmi2EnterEventMode(c), FMI2_OK);
        assert_eq!(fmi2Terminate(c), FMI2_OK);
        fmi2FreeInstance(c);
    }
}

/// The Model Exchange state machine (section 3.2.3) on a few transitions, and the functions of
/// one interface refused on an instance of the other with the reason.
#[test]
fn model_exchange_calling_sequence() {
    let c = initialize_me("me-sequence", 1.0, 0.0);
    let mut x = [0.0];
    unsafe {
        // Event Mode: no states set, no integrator step, no DoStep.
        assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), 1), FMI2_ERROR);
        assert!(messages("me-sequence").iter().any(|m| m.contains(
            "fmi2SetContinuousStates: illegal call sequence: not allowed in state EventMode"
        )));
        assert_eq!(fmi2Reset(c), FMI2_OK);
        // Instantiated: nominals yes, derivatives no.
        assert_eq!(
            fmi2GetNominalsOfContinuousStates(c, x.as_mut_ptr(), 1),
            FMI2_OK
        );
        assert_eq!(fmi2GetDerivatives(c, x.as_mut_ptr(), 1), FMI2_ERROR);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), FMI2_ERROR);
        assert!(messages("me-sequence").iter().any(|m| m.contains(
            "fmi2DoStep: a Co-Simulation function, but this instance was instantiated for Model Exchange"
        )));
        fmi2FreeInstance(c);
    }
    let cs = instantiate("cs-sequence", toy::GUID);
    initialize(cs, 1.0);
    unsafe {
        assert_eq!(fmi2EnterContinuousTimeMode(cs), FMI2_ERROR);
        assert!(messages("cs-sequence").iter().any(|m| m.contains(
            "a Model Exchange function, but this instance was instantiated for Co-Simulation"
        )));
        fmi2FreeInstance(cs);
    }
}

/// Wrong nx and ni, NaN states and times, null arrays: refused with the reason, nothing written.
#[test]
fn model_exchange_arguments_are_checked() {
    let c = initialize_me("me-args", 1.0, 0.0);
    event_iteration_and_continuous_mode(c);
    let name = "me-args";
    let mut two = [0.5, 0.5];
    unsafe {
        type Call = Box<dyn Fn() -> fmi2Status>;
        let p = two.as_mut_ptr();
        let nan = [f64::NAN];
        let cases: [(Call, &str); 4] = [
            (
                Box::new(move || fmi2SetContinuousStates(c, p, 2)),
                "nx = 2, but this model has 1",
            ),
            (
                Box::new(move || fmi2SetContinuousStates(c, nan.as_ptr(), 1)),
                "x = NaN rejected",
            ),
            (
                Box::new(move || fmi2SetContinuousStates(c, std::ptr::null(), 1)),
                "x[] is a null pointer",
            ),
            (
                Box::new(move || fmi2GetDerivatives(c, p, 0)),
                "nx = 0, but this model has 1",
            ),
        ];
        for (call, message) in cases {
            assert_eq!(call(), FMI2_ERROR, "{message}");
            assert!(
                messages(name).iter().any(|m| m.contains(message)),
                "{message}: {:?}",
                messages(name)
            );
            assert_eq!(fmi2Reset(c), FMI2_OK);
            assert_eq!(initialize_again(c), FMI2_OK);
        }
        assert_eq!(get_real(c, toy::X), (FMI2_OK, 0.0));
        assert_eq!(fmi2GetEventIndicators(c, two.as_mut_ptr(), 1), FMI2_ERROR);
        assert!(
            messages(name)
                .iter()
                .any(|m| m.contains("ni = 1, but this model has 0"))
        );
        assert_eq!(fmi2Reset(c), FMI2_OK);
        assert_eq!(initialize_again(c), FMI2_OK);
        assert_eq!(fmi2SetTime(c, f64::INFINITY), FMI2_ERROR);
        assert!(
            messages(name)
                .iter()
                .any(|m| m.contains("time = inf is not finite"))
        );
        fmi2FreeInstance(c);
    }
}

/// Back to Continuous-Time Mode after fmi2Reset, with the parameters of `initialize_me`'s
/// defaults.
fn initialize_again(c: fmi2Component) -> fmi2Status {
    unsafe {
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        fmi2EnterContinuousTimeMode(c)
    }
}

/// d(xdot)/dx = -a and d(xdot)/du = 1, combined by the seed; knowns and unknowns checked.
#[test]
fn directional_derivatives_of_the_toy() {
    let c = initialize_me("me-jacobian", 0.75, 1.0);
    let mut out = [0.0; 2];
    unsafe {
        let unknowns = [toy::XDOT, toy::X];
        let knowns = [toy::X, toy::U];
        assert_eq!(
            fmi2GetDirectionalDerivative(
                c,
                unknowns.as_ptr(),
                2,
                knowns.as_ptr(),
                2,
                [2.0, 3.0].as_ptr(),
                out.as_mut_ptr()
            ),
            FMI2_OK
        );
        assert_eq!(out, [-0.75 * 2.0 + 3.0, 2.0]);
        assert_eq!(
            fmi2GetDirectionalDerivative(
                c,
                unknowns.as_ptr(),
                1,
                [toy::A].as_ptr(),
                1,
                [1.0].as_ptr(),
                out.as_mut_ptr()
            ),
            FMI2_ERROR
        );
        assert!(
            messages("me-jacobian")
                .iter()
                .any(|m| m.contains("vKnown_ref 3 (a) is not an input or a continuous state"))
        );
        fmi2FreeInstance(c);
    }
}

/// An FMU state taken in Continuous-Time Mode restores the states and the mode; a
/// Co-Simulation state is not accepted by a Model Exchange instance.
#[test]
fn fmu_states_in_model_exchange() {
    let c = initialize_me("me-state", 1.0, 0.0);
    event_iteration_and_continuous_mode(c);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(fmi2SetContinuousStates(c, [0.25].as_ptr(), 1), FMI2_OK);
        assert_eq!(fmi2GetFMUstate(c, &mut state), FMI2_OK);
        assert_eq!(fmi2SetContinuousStates(c, [0.5].as_ptr(), 1), FMI2_OK);
        assert_eq!(fmi2EnterEventMode(c), FMI2_OK);
        assert_eq!(fmi2SetFMUstate(c, state), FMI2_OK);
        let mut dx = [0.0];
        assert_eq!(fmi2GetDerivatives(c, dx.as_mut_ptr(), 1), FMI2_OK);
        assert_eq!(dx, [-0.25]);
        // Back in Continuous-Time Mode: states may be set again.
        assert_eq!(fmi2SetContinuousStates(c, [0.5].as_ptr(), 1), FMI2_OK);

        let cs = instantiate("cs-state", toy::GUID);
        initialize(cs, 1.0);
        let mut cs_state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(cs, &mut cs_state), FMI2_OK);
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(cs, cs_state, &mut size), FMI2_OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2SerializeFMUstate(cs, cs_state, bytes.as_mut_ptr().cast(), size),
            FMI2_OK
        );
        let mut other: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), size, &mut other),
            FMI2_ERROR
        );
        assert!(messages("me-state").iter().any(|m| {
            m.contains("in state StepComplete, which a Model Exchange instance cannot be in")
        }));
        fmi2FreeInstance(cs);
        fmi2FreeInstance(c);
    }
}
