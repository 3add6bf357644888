//! Fault injection: arguments no importer should pass. Every case must return an error (with
//! one logged reason where there is an instance to log for) and must neither crash the process
//! nor disturb the instance beyond putting it in the error state.

use std::ffi::{CString, c_char, c_void};

use fmi::fmi2::binding as b;

use super::calling_sequence::drive;
use super::checks::{self, Failures};
use super::description::{Causality, Kind, Variable};
use super::fmu::{self, CO_SIMULATION, ERROR, Fmu, Instance, OK, fmi2Component, fmi2Status};
use super::log_sink::LogSink;
use super::standard::State;

/// Instantiate with the given arguments and a logger into `sink`.
#[allow(clippy::too_many_arguments)]
unsafe fn instantiate(
    fmu: &Fmu,
    name: *const c_char,
    fmu_type: b::fmi2Type,
    guid: *const c_char,
    resources: *const c_char,
    callbacks: *const b::fmi2CallbackFunctions,
    logging_on: bool,
) -> fmi2Component {
    unsafe {
        fmu.lib.fmi2Instantiate(
            name,
            fmu_type,
            guid,
            resources,
            callbacks,
            0,
            i32::from(logging_on),
        )
    }
}

#[test]
fn instantiate_rejects_bad_arguments_with_one_message() {
    let mut failures = Failures::default();
    let mut cases = 0;
    for fmu in fmu::all() {
        let guid = fmu.guid();
        let wrong_guid = c"{00000000-0000-0000-0000-000000000000}";
        let name = c"hostile";
        let bad_utf8 = b"heli\xff\xfe\0";
        let resources = c"file:///nonexistent";
        // (case, instanceName, fmuType, GUID)
        let cases_list: [(&str, *const c_char, b::fmi2Type, *const c_char); 8] = [
            (
                "null instanceName",
                std::ptr::null(),
                CO_SIMULATION,
                guid.as_ptr(),
            ),
            (
                "instanceName not UTF-8",
                bad_utf8.as_ptr() as *const c_char,
                CO_SIMULATION,
                guid.as_ptr(),
            ),
            ("null GUID", name.as_ptr(), CO_SIMULATION, std::ptr::null()),
            (
                "wrong GUID",
                name.as_ptr(),
                CO_SIMULATION,
                wrong_guid.as_ptr(),
            ),
            (
                "GUID not UTF-8",
                name.as_ptr(),
                CO_SIMULATION,
                bad_utf8.as_ptr() as *const c_char,
            ),
            ("empty GUID", name.as_ptr(), CO_SIMULATION, c"".as_ptr()),
            (
                "fmuType = fmi2ModelExchange",
                name.as_ptr(),
                b::fmi2Type_fmi2ModelExchange,
                guid.as_ptr(),
            ),
            ("fmuType = 7", name.as_ptr(), 7, guid.as_ptr()),
        ];
        for (case, n, ty, g) in cases_list {
            // Model Exchange is a valid fmuType for an FMU that declares it (model_exchange.rs).
            if ty == b::fmi2Type_fmi2ModelExchange && fmu.description.model_exchange {
                continue;
            }
            for logging_on in [true, false] {
                cases += 1;
                let sink = LogSink::default();
                let callbacks = fmu::callbacks(&sink);
                let c = unsafe {
                    instantiate(fmu, n, ty, g, resources.as_ptr(), &callbacks, logging_on)
                };
                let case = format!(
                    "{}: fmi2Instantiate with {case} (loggingOn={logging_on})",
                    fmu.id()
                );
                if !c.is_null() {
                    failures.push(format!("{case}: returned an instance"));
                    unsafe { fmu.lib.fmi2FreeInstance(c) };
                    continue;
                }
                // The reason is reported whether or not debug logging was asked for.
                let records = sink.take();
                // With no valid name, the FMU cannot name the instance: any name will do.
                let expected_name = if n.is_null() || case.contains("instanceName") {
                    records
                        .first()
                        .and_then(|r| r.instance.clone())
                        .unwrap_or_default()
                } else {
                    "hostile".to_string()
                };
                if let Some(p) =
                    checks::error_log_problem(&records, &expected_name, "fmi2Instantiate")
                {
                    failures.push(format!("{case}: {p}"));
                }
            }
        }
        // No callback structure: nothing to report through, but no crash and no instance.
        cases += 1;
        let c = unsafe {
            instantiate(
                fmu,
                name.as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                resources.as_ptr(),
                std::ptr::null(),
                true,
            )
        };
        failures.check(c.is_null(), || {
            format!(
                "{}: fmi2Instantiate with null callbacks returned an instance",
                fmu.id()
            )
        });
    }
    failures.assert_none("hostile fmi2Instantiate", cases);
}

/// A null logger, null memory callbacks or a null resource location are not needed by these
/// FMUs (canNotUseMemoryManagementFunctions=true, no resources): whatever the FMU decides, it
/// must not crash, and an instance it returns must work.
#[test]
fn instantiate_without_optional_callbacks_is_safe() {
    for fmu in fmu::all() {
        let sink = LogSink::default();
        let full = fmu::callbacks(&sink);
        let variants = [
            (
                "null logger",
                b::fmi2CallbackFunctions {
                    logger: None,
                    ..full
                },
                true,
            ),
            (
                "null memory callbacks",
                b::fmi2CallbackFunctions {
                    allocateMemory: None,
                    freeMemory: None,
                    ..full
                },
                true,
            ),
            ("null resource location", full, false),
        ];
        for (case, callbacks, with_resources) in variants {
            let resources = if with_resources {
                c"file:///nonexistent".as_ptr()
            } else {
                std::ptr::null()
            };
            let c = unsafe {
                instantiate(
                    fmu,
                    c"optional".as_ptr(),
                    CO_SIMULATION,
                    fmu.guid().as_ptr(),
                    resources,
                    &callbacks,
                    true,
                )
            };
            if c.is_null() {
                continue;
            }
            let d = &fmu.description;
            unsafe {
                let lib = &fmu.lib;
                assert_eq!(
                    lib.fmi2SetupExperiment(c, 0, 0.0, d.start_time, 0, 0.0),
                    OK,
                    "{case}"
                );
                assert_eq!(lib.fmi2EnterInitializationMode(c), OK, "{case}");
                assert!(lib.fmi2ExitInitializationMode(c) <= fmu::WARNING, "{case}");
                assert_eq!(
                    lib.fmi2DoStep(c, d.start_time, d.step_size, 1),
                    OK,
                    "{case}"
                );
                // An error with no logger to report it to.
                assert_eq!(lib.fmi2DoStep(c, d.start_time, -1.0, 1), ERROR, "{case}");
                lib.fmi2FreeInstance(c);
            }
        }
    }
}

/// Every function that takes an instance, called with `c` and otherwise harmless arguments.
/// Returns None for fmi2FreeInstance (no status).
unsafe fn call_on_handle(
    lib: &b::Fmi2Binding,
    c: fmi2Component,
    which: usize,
) -> Option<fmi2Status> {
    let vr = [1u32];
    let mut real = [0.0f64];
    let mut int = [0i32];
    let mut strs: [*const c_char; 1] = [std::ptr::null()];
    let mut st: b::fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0usize;
    let mut buf = [0 as c_char; 16];
    let mut status: fmi2Status = 0;
    let order = [1i32];
    let cats = [c"logStatusError".as_ptr()];
    unsafe {
        Some(match which {
            0 => lib.fmi2SetDebugLogging(c, 1, 1, cats.as_ptr()),
            1 => lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            2 => lib.fmi2EnterInitializationMode(c),
            3 => lib.fmi2ExitInitializationMode(c),
            4 => lib.fmi2Terminate(c),
            5 => lib.fmi2Reset(c),
            6 => lib.fmi2GetReal(c, vr.as_ptr(), 1, real.as_mut_ptr()),
            7 => lib.fmi2GetInteger(c, vr.as_ptr(), 1, int.as_mut_ptr()),
            8 => lib.fmi2GetBoolean(c, vr.as_ptr(), 1, int.as_mut_ptr()),
            9 => lib.fmi2GetString(c, vr.as_ptr(), 1, strs.as_mut_ptr()),
            10 => lib.fmi2SetReal(c, vr.as_ptr(), 1, real.as_ptr()),
            11 => lib.fmi2SetInteger(c, vr.as_ptr(), 1, int.as_ptr()),
            12 => lib.fmi2SetBoolean(c, vr.as_ptr(), 1, int.as_ptr()),
            13 => lib.fmi2SetString(c, vr.as_ptr(), 1, strs.as_ptr()),
            14 => lib.fmi2GetFMUstate(c, &mut st),
            15 => lib.fmi2SetFMUstate(c, st),
            16 => lib.fmi2FreeFMUstate(c, &mut st),
            17 => lib.fmi2SerializedFMUstateSize(c, st, &mut size),
            18 => lib.fmi2SerializeFMUstate(c, st, buf.as_mut_ptr(), buf.len()),
            19 => lib.fmi2DeSerializeFMUstate(c, buf.as_ptr(), buf.len(), &mut st),
            20 => lib.fmi2GetDirectionalDerivative(
                c,
                vr.as_ptr(),
                1,
                vr.as_ptr(),
                1,
                real.as_ptr(),
                real.as_mut_ptr(),
            ),
            21 => lib.fmi2SetRealInputDerivatives(c, vr.as_ptr(), 1, order.as_ptr(), real.as_ptr()),
            22 => lib.fmi2GetRealOutputDerivatives(
                c,
                vr.as_ptr(),
                1,
                order.as_ptr(),
                real.as_mut_ptr(),
            ),
            23 => lib.fmi2DoStep(c, 0.0, 0.001, 1),
            24 => lib.fmi2CancelStep(c),
            25 => lib.fmi2GetStatus(c, 0, &mut status),
            26 => lib.fmi2GetRealStatus(c, 2, real.as_mut_ptr()),
            27 => lib.fmi2GetIntegerStatus(c, 0, int.as_mut_ptr()),
            28 => lib.fmi2GetBooleanStatus(c, 3, int.as_mut_ptr()),
            29 => lib.fmi2GetStringStatus(c, 1, strs.as_mut_ptr()),
            30 => {
                lib.fmi2FreeInstance(c);
                return None;
            }
            _ => unreachable!(),
        })
    }
}

const HANDLE_FUNCTIONS: usize = 31;

/// A null instance, a pointer to memory that is not an instance, and a misaligned pointer are
/// recognised by every function: fmi2Error, and the memory is left alone.
#[test]
fn every_function_rejects_a_null_or_foreign_instance() {
    let mut failures = Failures::default();
    let mut cases = 0;
    for fmu in fmu::all() {
        // Room for any handle layout, 16-byte aligned, and readable: the FMU may look at it.
        #[repr(C, align(16))]
        struct Bogus([u8; 256]);
        let mut bogus = Bogus([0x5a; 256]);
        let bogus_ptr = bogus.0.as_mut_ptr() as *mut c_void;
        let misaligned = unsafe { bogus.0.as_mut_ptr().add(1) } as *mut c_void;
        // A live FMU state is readable memory that is not an instance either.
        let owner = fmu.instance("owner");
        let (_, state) = owner.get_state();
        for (what, c) in [
            ("null instance", std::ptr::null_mut()),
            ("foreign memory", bogus_ptr),
            ("misaligned pointer", misaligned),
            ("an FMU state", state),
        ] {
            for which in 0..HANDLE_FUNCTIONS {
                cases += 1;
                let status = unsafe { call_on_handle(&fmu.lib, c, which) };
                if let Some(s) = status {
                    failures.check(s == ERROR, || {
                        format!("{}: function #{which} on {what} returned {s}", fmu.id())
                    });
                }
            }
        }
        failures.check(bogus.0.iter().all(|b| *b == 0x5a), || {
            format!(
                "{}: a call wrote into memory that is not an instance",
                fmu.id()
            )
        });
        // The owner of the state is untouched.
        let (s, _) = owner.get_state();
        failures.check(s == OK, || format!("{}: owner disturbed", fmu.id()));
        owner.sink.take();
    }
    failures.assert_none("null and foreign instances", cases);
}

pub type Case<'a> = (
    &'a str,
    &'a str,
    Box<dyn Fn(&Instance<'_>) -> fmi2Status + 'a>,
);

/// Null arrays, absurd nvr, unknown and mistyped value references, on an initialized instance.
pub fn pointer_and_reference_cases(fmu: &Fmu) -> Vec<Case<'_>> {
    let mut cases: Vec<Case<'_>> = Vec::new();
    let d = &fmu.description;
    let unknown = d.unused_vr();
    let any_real = d.of_access(Kind::Real).next().expect("a Real").vr;
    let one = [1.0f64];
    macro_rules! case {
        ($name:expr, $f:expr, $body:expr) => {
            cases.push(($name, $f, Box::new($body)))
        };
    }
    // Null arrays with nvr = 1.
    case!("GetReal null vr", "fmi2GetReal", move |i| unsafe {
        let mut v = [0.0];
        i.lib()
            .fmi2GetReal(i.c, std::ptr::null(), 1, v.as_mut_ptr())
    });
    case!("GetReal null value", "fmi2GetReal", move |i| unsafe {
        i.lib()
            .fmi2GetReal(i.c, [any_real].as_ptr(), 1, std::ptr::null_mut())
    });
    case!("SetReal null vr", "fmi2SetReal", move |i| unsafe {
        i.lib().fmi2SetReal(i.c, std::ptr::null(), 1, one.as_ptr())
    });
    case!("SetReal null value", "fmi2SetReal", move |i| unsafe {
        i.lib()
            .fmi2SetReal(i.c, [any_real].as_ptr(), 1, std::ptr::null())
    });
    case!("GetInteger null value", "fmi2GetInteger", move |i| unsafe {
        i.lib()
            .fmi2GetInteger(i.c, [any_real].as_ptr(), 1, std::ptr::null_mut())
    });
    case!("SetInteger null vr", "fmi2SetInteger", move |i| unsafe {
        i.lib()
            .fmi2SetInteger(i.c, std::ptr::null(), 1, [0].as_ptr())
    });
    case!("GetBoolean null value", "fmi2GetBoolean", move |i| unsafe {
        i.lib()
            .fmi2GetBoolean(i.c, [any_real].as_ptr(), 1, std::ptr::null_mut())
    });
    case!("SetBoolean null value", "fmi2SetBoolean", move |i| unsafe {
        i.lib()
            .fmi2SetBoolean(i.c, [any_real].as_ptr(), 1, std::ptr::null())
    });
    case!("GetString null value", "fmi2GetString", move |i| unsafe {
        i.lib()
            .fmi2GetString(i.c, [any_real].as_ptr(), 1, std::ptr::null_mut())
    });
    case!("SetString null value", "fmi2SetString", move |i| unsafe {
        i.lib()
            .fmi2SetString(i.c, [any_real].as_ptr(), 1, std::ptr::null())
    });
    // Absurd nvr with a one-element array: must be refused before anything is read.
    for (label, n) in [
        ("nvr = 2^20 + 1", (1usize << 20) + 1),
        ("nvr = 2^40", 1usize << 40),
        ("nvr = usize::MAX", usize::MAX),
    ] {
        case!(label, "fmi2GetReal", move |i| unsafe {
            let mut v = [0.0];
            i.lib()
                .fmi2GetReal(i.c, [any_real].as_ptr(), n, v.as_mut_ptr())
        });
        case!(label, "fmi2SetReal", move |i| unsafe {
            i.lib()
                .fmi2SetReal(i.c, [any_real].as_ptr(), n, one.as_ptr())
        });
        case!(label, "fmi2SetDebugLogging", move |i| unsafe {
            let cats = [c"logEvents".as_ptr()];
            i.lib().fmi2SetDebugLogging(i.c, 1, n, cats.as_ptr())
        });
    }
    // Unknown value references, for every type.
    for (label, vr) in [("unknown vr", unknown), ("vr = u32::MAX", u32::MAX)] {
        case!(label, "fmi2GetReal", move |i| i.get_real(&[vr]).0);
        case!(label, "fmi2SetReal", move |i| i.set_real(&[vr], &[0.0]));
        case!(label, "fmi2GetInteger", move |i| i.get_integer(&[vr]).0);
        case!(label, "fmi2SetInteger", move |i| i.set_integer(&[vr], &[0]));
        case!(label, "fmi2GetBoolean", move |i| i.get_boolean(&[vr]).0);
        case!(label, "fmi2SetBoolean", move |i| i.set_boolean(&[vr], &[0]));
        case!(label, "fmi2GetString", move |i| unsafe {
            let mut s: [*const c_char; 1] = [std::ptr::null()];
            i.lib().fmi2GetString(i.c, [vr].as_ptr(), 1, s.as_mut_ptr())
        });
        // A known reference after the unknown one changes nothing about the verdict.
        case!(label, "fmi2GetReal", move |i| i.get_real(&[any_real, vr]).0);
    }
    // Value references of the wrong type: every variable through every other accessor.
    for v in &d.variables {
        let vr = v.vr;
        let access = v.access();
        // References are unique per type only, so a Real vr may also be an Integer's.
        let also = |k: Kind| d.variable(vr, k).is_some();
        if access != Kind::Real && !also(Kind::Real) {
            case!("wrong type", "fmi2GetReal", move |i| i.get_real(&[vr]).0);
            case!("wrong type", "fmi2SetReal", move |i| i
                .set_real(&[vr], &[0.0]));
        }
        if access != Kind::Integer && !also(Kind::Integer) {
            case!("wrong type", "fmi2GetInteger", move |i| i
                .get_integer(&[vr])
                .0);
            case!("wrong type", "fmi2SetInteger", move |i| i
                .set_integer(&[vr], &[1]));
        }
        if access != Kind::Boolean && !also(Kind::Boolean) {
            case!("wrong type", "fmi2GetBoolean", move |i| i
                .get_boolean(&[vr])
                .0);
            case!("wrong type", "fmi2SetBoolean", move |i| i
                .set_boolean(&[vr], &[1]));
        }
        case!("wrong type", "fmi2GetString", move |i| unsafe {
            let mut s: [*const c_char; 1] = [std::ptr::null()];
            i.lib().fmi2GetString(i.c, [vr].as_ptr(), 1, s.as_mut_ptr())
        });
        case!("wrong type", "fmi2SetString", move |i| unsafe {
            let s = [c"text".as_ptr()];
            i.lib().fmi2SetString(i.c, [vr].as_ptr(), 1, s.as_ptr())
        });
    }
    // Null pointers of the FMU-state and status functions.
    case!("null FMUstate pointer", "fmi2GetFMUstate", |i| unsafe {
        i.lib().fmi2GetFMUstate(i.c, std::ptr::null_mut())
    });
    case!("null FMUstate", "fmi2SetFMUstate", |i| i
        .set_state(std::ptr::null_mut()));
    case!("null FMUstate pointer", "fmi2FreeFMUstate", |i| unsafe {
        i.lib().fmi2FreeFMUstate(i.c, std::ptr::null_mut())
    });
    case!("null FMUstate", "fmi2SerializedFMUstateSize", |i| unsafe {
        let mut n = 0;
        i.lib()
            .fmi2SerializedFMUstateSize(i.c, std::ptr::null_mut(), &mut n)
    });
    case!(
        "null size pointer",
        "fmi2SerializedFMUstateSize",
        |i| unsafe {
            let (_, st) = i.get_state();
            i.lib()
                .fmi2SerializedFMUstateSize(i.c, st, std::ptr::null_mut())
        }
    );
    case!("null buffer", "fmi2SerializeFMUstate", |i| unsafe {
        let (_, st) = i.get_state();
        i.lib()
            .fmi2SerializeFMUstate(i.c, st, std::ptr::null_mut(), 100)
    });
    case!(
        "buffer one byte short",
        "fmi2SerializeFMUstate",
        |i| unsafe {
            let (_, st) = i.get_state();
            let mut n = 0;
            i.lib().fmi2SerializedFMUstateSize(i.c, st, &mut n);
            let mut buf = vec![0 as c_char; n - 1];
            i.lib()
                .fmi2SerializeFMUstate(i.c, st, buf.as_mut_ptr(), buf.len())
        }
    );
    case!("null bytes", "fmi2DeSerializeFMUstate", |i| unsafe {
        let mut st = std::ptr::null_mut();
        i.lib()
            .fmi2DeSerializeFMUstate(i.c, std::ptr::null(), 64, &mut st)
    });
    case!("size 0", "fmi2DeSerializeFMUstate", |i| unsafe {
        let buf = [0 as c_char; 4];
        let mut st = std::ptr::null_mut();
        i.lib()
            .fmi2DeSerializeFMUstate(i.c, buf.as_ptr(), 0, &mut st)
    });
    case!(
        "null FMUstate pointer",
        "fmi2DeSerializeFMUstate",
        |i| unsafe {
            let buf = [0 as c_char; 64];
            i.lib()
                .fmi2DeSerializeFMUstate(i.c, buf.as_ptr(), buf.len(), std::ptr::null_mut())
        }
    );
    case!("null value", "fmi2GetRealStatus", |i| unsafe {
        i.lib().fmi2GetRealStatus(i.c, 2, std::ptr::null_mut())
    });
    case!("null value", "fmi2GetBooleanStatus", |i| unsafe {
        i.lib().fmi2GetBooleanStatus(i.c, 3, std::ptr::null_mut())
    });
    case!("null value", "fmi2GetStatus", |i| unsafe {
        i.lib().fmi2GetStatus(i.c, 0, std::ptr::null_mut())
    });
    case!("unknown status kind 99", "fmi2GetRealStatus", |i| unsafe {
        let mut v = 0.0;
        i.lib().fmi2GetRealStatus(i.c, 99, &mut v)
    });
    case!(
        "unknown status kind 99",
        "fmi2GetBooleanStatus",
        |i| unsafe {
            let mut v = 0;
            i.lib().fmi2GetBooleanStatus(i.c, 99, &mut v)
        }
    );
    // Null and invalid category strings.
    case!("null categories", "fmi2SetDebugLogging", |i| unsafe {
        i.lib().fmi2SetDebugLogging(i.c, 1, 1, std::ptr::null())
    });
    case!("null category", "fmi2SetDebugLogging", |i| unsafe {
        let cats = [std::ptr::null()];
        i.lib().fmi2SetDebugLogging(i.c, 1, 1, cats.as_ptr())
    });
    case!("category not UTF-8", "fmi2SetDebugLogging", |i| unsafe {
        let cats = [c"log\xffEvents".as_ptr()];
        i.lib().fmi2SetDebugLogging(i.c, 1, 1, cats.as_ptr())
    });
    case!("unknown category", "fmi2SetDebugLogging", |i| {
        i.set_debug_logging(true, &["logEverything"])
    });
    // Time arguments of fmi2DoStep.
    let t0 = d.start_time;
    let h = d.step_size;
    for (label, t, step) in [
        ("h = 0", t0, 0.0),
        ("h < 0", t0, -h),
        ("h = NaN", t0, f64::NAN),
        ("h = inf", t0, f64::INFINITY),
        ("t = NaN", f64::NAN, h),
        ("t = -inf", f64::NEG_INFINITY, h),
        ("t is not the current time", t0 + 10.0 * h, h),
    ] {
        case!(label, "fmi2DoStep", move |i| i.do_step(t, step));
    }
    cases
}

#[test]
fn bad_pointers_sizes_and_references_are_rejected_on_a_live_instance() {
    let mut failures = Failures::default();
    let mut n = 0;
    for fmu in fmu::all() {
        for (label, function, body) in pointer_and_reference_cases(fmu) {
            n += 1;
            let inst = drive(fmu, State::StepComplete, "hostile").expect("initialized");
            let case = format!("{function} with {label}");
            let status = body(&inst);
            let before = failures.count();
            checks::expect_rejected(&mut failures, &inst, status, function, &case);
            if failures.count() == before {
                checks::expect_error_state_then_recover(&mut failures, &inst, &case);
            }
        }
    }
    failures.assert_none("bad pointers, sizes and references", n);
}

/// nvr = 0 is a valid call that touches nothing, so null arrays are fine with it.
#[test]
fn zero_references_with_null_arrays_are_a_no_op() {
    for fmu in fmu::all() {
        let inst = drive(fmu, State::StepComplete, "empty").expect("initialized");
        let lib = inst.lib();
        let c = inst.c;
        let null_r = std::ptr::null_mut::<f64>();
        let null_i = std::ptr::null_mut::<i32>();
        unsafe {
            let results = [
                lib.fmi2GetReal(c, std::ptr::null(), 0, null_r),
                lib.fmi2SetReal(c, std::ptr::null(), 0, null_r),
                lib.fmi2GetInteger(c, std::ptr::null(), 0, null_i),
                lib.fmi2SetInteger(c, std::ptr::null(), 0, null_i),
                lib.fmi2GetBoolean(c, std::ptr::null(), 0, null_i),
                lib.fmi2SetBoolean(c, std::ptr::null(), 0, null_i),
                lib.fmi2GetString(c, std::ptr::null(), 0, std::ptr::null_mut()),
                lib.fmi2SetString(c, std::ptr::null(), 0, std::ptr::null()),
            ];
            assert_eq!(results, [OK; 8], "{}", fmu.id());
        }
        let records = inst.sink.take();
        assert!(
            records.iter().all(|r| r.status != ERROR),
            "{}: {records:?}",
            fmu.id()
        );
        assert_eq!(
            inst.do_step(fmu.description.start_time, fmu.description.step_size),
            OK
        );
    }
}

/// NaN, infinities, values outside [min, max] and Enumeration values that are not items are
/// rejected, and the variable keeps its previous value.
#[test]
fn non_finite_and_out_of_range_values_are_rejected_and_change_nothing() {
    let mut failures = Failures::default();
    let mut n = 0;
    for fmu in fmu::all() {
        let d = &fmu.description;
        // Real inputs after initialization, Real parameters before it.
        let targets: Vec<(&Variable, State)> = d
            .of_access(Kind::Real)
            .filter(|v| v.causality == Causality::Input)
            .map(|v| (v, State::StepComplete))
            .chain(
                d.of_access(Kind::Real)
                    .filter(|v| v.causality == Causality::Parameter)
                    .map(|v| (v, State::Instantiated)),
            )
            .collect();
        for (v, state) in targets {
            let mut bad = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
            if let Some(min) = v.min {
                bad.push(min - 1.0);
            }
            if let Some(max) = v.max {
                bad.push(max + 1.0);
            }
            for x in bad {
                n += 1;
                let inst = drive(fmu, state, "values").expect("reachable");
                let case = format!("{} = {x} in {state:?}", v.name);
                let status = inst.set_real(&[v.vr], &[x]);
                checks::expect_rejected(&mut failures, &inst, status, "fmi2SetReal", &case);
                // Read back (allowed in the error state): the old value is still there.
                let (s, got) = inst.get_real(&[v.vr]);
                let expected = v.real_start();
                failures.check(s == OK && got[0] == expected, || {
                    format!(
                        "{}: {case}: value afterwards {got:?} (status {s}), expected {expected}",
                        fmu.id()
                    )
                });
                inst.sink.take();
            }
        }
        for v in d.variables.iter().filter(|v| v.kind == Kind::Enumeration) {
            let lo = *v.enum_items.iter().min().expect("items");
            let hi = *v.enum_items.iter().max().expect("items");
            for x in [lo - 1, hi + 1, i32::MIN, i32::MAX] {
                if v.enum_items.contains(&x) {
                    continue;
                }
                n += 1;
                let inst = drive(fmu, State::Instantiated, "enum").expect("instantiated");
                let case = format!("{} = {x} (not an item)", v.name);
                let status = inst.set_integer(&[v.vr], &[x]);
                checks::expect_rejected(&mut failures, &inst, status, "fmi2SetInteger", &case);
                let (s, got) = inst.get_integer(&[v.vr]);
                failures.check(s == OK && got[0] == v.integer_start(), || {
                    format!("{}: {case}: value afterwards {got:?}", fmu.id())
                });
                inst.sink.take();
            }
        }
    }
    failures.assert_none("non-finite and out-of-range values", n);
}

/// Finite but huge inputs (1e308) whose computed values overflow: every fmi2GetReal of a
/// computed variable (an output or a derivative) returns finite values with fmi2OK, or
/// fmi2Error with one message naming it, never an infinity or NaN.
#[test]
fn overflowing_computed_values_are_errors_not_infinities() {
    let mut failures = Failures::default();
    let mut n = 0;
    for fmu in fmu::all() {
        let d = &fmu.description;
        let inputs: Vec<u32> = d
            .of_access(Kind::Real)
            .filter(|v| v.causality == Causality::Input)
            .map(|v| v.vr)
            .collect();
        let computed: Vec<&Variable> = d
            .of_access(Kind::Real)
            .filter(|v| v.causality == Causality::Output || d.is_computed_derivative(v))
            .collect();
        let mut errors = 0;
        for v in &computed {
            n += 1;
            let inst = drive(fmu, State::StepComplete, "overflow").expect("reachable");
            assert_eq!(inst.set_real(&inputs, &vec![1e308; inputs.len()]), OK);
            inst.sink.take();
            let (s, got) = inst.get_real(&[v.vr]);
            let case = format!("{} with every input at 1e308", v.name);
            if s == OK {
                failures.check(got[0].is_finite(), || {
                    format!("{}: {case}: fmi2OK with {}", fmu.id(), got[0])
                });
                inst.sink.take();
            } else {
                errors += 1;
                checks::expect_rejected(&mut failures, &inst, s, "fmi2GetReal", &case);
            }
        }
        // The controller's voltages overflow (kp 1e308): the case is exercised.
        if fmu.id() == "heli_controller" {
            failures.check(errors > 0, || {
                "heli_controller: no computed value overflowed".into()
            });
        }
    }
    failures.assert_none("overflowing computed values", n);
}

/// fmi2SetupExperiment with impossible times.
#[test]
fn impossible_experiments_are_rejected() {
    let mut failures = Failures::default();
    let mut n = 0;
    for fmu in fmu::all() {
        for (label, start, stop_defined, stop) in [
            ("startTime = NaN", f64::NAN, 0, 0.0),
            ("startTime = inf", f64::INFINITY, 0, 0.0),
            ("stopTime < startTime", 1.0, 1, 0.5),
            ("stopTime = NaN", 0.0, 1, f64::NAN),
        ] {
            n += 1;
            let inst = fmu.instance("experiment");
            let status = unsafe {
                inst.lib()
                    .fmi2SetupExperiment(inst.c, 0, 0.0, start, stop_defined, stop)
            };
            checks::expect_rejected(&mut failures, &inst, status, "fmi2SetupExperiment", label);
        }
        // A declared stopTime cannot be stepped past.
        n += 1;
        let inst = fmu.instance("stop");
        let d = &fmu.description;
        let stop = d.start_time + 2.0 * d.step_size;
        unsafe {
            assert_eq!(
                inst.lib()
                    .fmi2SetupExperiment(inst.c, 0, 0.0, d.start_time, 1, stop),
                OK
            );
        }
        assert_eq!(inst.enter_init(), OK);
        assert!(inst.exit_init() <= fmu::WARNING);
        inst.sink.take();
        let status = inst.do_step(d.start_time, 10.0 * d.step_size);
        checks::expect_rejected(
            &mut failures,
            &inst,
            status,
            "fmi2DoStep",
            "step past stopTime",
        );
    }
    failures.assert_none("impossible experiments", n);
}

/// Instance names are copied: the caller may free its string right after fmi2Instantiate.
#[test]
fn instance_name_is_copied() {
    for fmu in fmu::all() {
        let sink = LogSink::default();
        let callbacks = fmu::callbacks(&sink);
        let name = CString::new("transient-name").unwrap();
        let c = unsafe {
            instantiate(
                fmu,
                name.as_ptr(),
                CO_SIMULATION,
                fmu.guid().as_ptr(),
                c"".as_ptr(),
                &callbacks,
                true,
            )
        };
        assert!(!c.is_null());
        drop(name);
        unsafe {
            assert_eq!(fmu.lib.fmi2DoStep(c, 0.0, -1.0, 1), ERROR);
            fmu.lib.fmi2FreeInstance(c);
        }
        let records = sink.take();
        assert!(
            records
                .iter()
                .filter(|r| r.status == ERROR)
                .all(|r| r.instance.as_deref() == Some("transient-name")),
            "{records:?}"
        );
    }
}

/// An aligned pointer to memory that is not even readable (a PROT_NONE page) is not an
/// instance: every function must reject it without touching it.
#[test]
fn every_function_rejects_a_pointer_to_unreadable_memory() {
    let page = unsafe {
        libc::mmap(
            std::ptr::null_mut(),
            4096,
            libc::PROT_NONE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        )
    };
    assert_ne!(page, libc::MAP_FAILED);
    let mut failures = Failures::default();
    let mut cases = 0;
    for fmu in fmu::all() {
        for which in 0..HANDLE_FUNCTIONS {
            cases += 1;
            if let Some(s) = unsafe { call_on_handle(&fmu.lib, page, which) } {
                failures.check(s == ERROR, || {
                    format!(
                        "{}: function #{which} on an unreadable page returned {s}",
                        fmu.id()
                    )
                });
            }
        }
    }
    unsafe { libc::munmap(page, 4096) };
    failures.assert_none("unreadable instance pointers", cases);
}

/// Freeing an instance twice, after a new instance was created (which may get the freed
/// memory), must not free or disturb the new instance; calls on the freed handle are errors,
/// also the first call after the free on the thread whose last call used that instance.
#[test]
fn a_freed_instance_handle_does_not_alias_a_newer_instance() {
    for fmu in fmu::all() {
        let d = &fmu.description;
        let old = fmu.instance("old");
        let stale = old.c;
        assert_eq!(unsafe { fmu.lib.fmi2Reset(stale) }, OK);
        old.free();
        assert_eq!(unsafe { fmu.lib.fmi2Reset(stale) }, ERROR);
        let newer = drive(fmu, State::StepComplete, "newer").expect("initialized");
        unsafe {
            assert_eq!(
                fmu.lib.fmi2DoStep(stale, d.start_time, d.step_size, 1),
                ERROR
            );
            fmu.lib.fmi2FreeInstance(stale);
        }
        assert_eq!(
            newer.do_step(d.start_time, d.step_size),
            OK,
            "{}: the newer instance was hit through a stale handle",
            fmu.id()
        );
        let t = d.start_time + d.step_size;
        assert_eq!(newer.do_step(t, d.step_size), OK);
    }
}

/// FMI 2.0 (fmi2Instantiate): the FMU checks that fmuGUID is the guid of *its* model
/// description, so heli_plant.fmu given the controller's GUID must refuse it (and the other
/// way round).
#[test]
fn a_guid_of_another_fmu_is_rejected() {
    let fmus = fmu::all();
    for lib in fmus {
        for other in fmus.iter().filter(|f| f.id() != lib.id()) {
            let sink = LogSink::default();
            let callbacks = fmu::callbacks(&sink);
            let c = unsafe {
                instantiate(
                    lib,
                    c"cross".as_ptr(),
                    CO_SIMULATION,
                    other.guid().as_ptr(),
                    std::ptr::null(),
                    &callbacks,
                    true,
                )
            };
            if !c.is_null() {
                unsafe { lib.lib.fmi2FreeInstance(c) };
            }
            assert!(
                c.is_null(),
                "{}.so instantiated the GUID of {}",
                lib.id(),
                other.id()
            );
        }
    }
}
