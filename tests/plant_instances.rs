//! Instances of `dist/heli_plant.fmu` are independent: two instances stepped on two threads at
//! once give exactly the trajectories they give alone; and fmi2Instantiate refuses a wrong GUID
//! or fmuType cleanly (a null instance, a logged reason).

mod common;

use std::ffi::CString;

use fmi::fmi2::binding as raw;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;

use common::{Initialize, import, instantiate, vr};

/// Run 5 s at h = 1 ms with a scenario-specific input; return the pitch/yaw bits.
fn trajectory(import: &Fmi2Import, instance_name: &str, variant: u32) -> Vec<[u64; 2]> {
    let mut fmu = instantiate(import, instance_name);
    let scale = 1.0 + 0.1 * f64::from(variant);
    fmu.set_real(
        &[vr(import, "m"), vr(import, "pitch_start")],
        &[1.387 * scale, 0.05 * scale],
    )
    .unwrap();
    fmu.enter_init(0.0, None).unwrap();
    fmu.exit_init().unwrap();
    let inputs = [vr(import, "V_p"), vr(import, "V_y")];
    let outputs = [vr(import, "pitch"), vr(import, "yaw")];
    let mut out = Vec::with_capacity(5000);
    for k in 0..5000 {
        let t = k as f64 * 1e-3;
        fmu.set_real(&inputs, &[13.0 * scale + (3.0 * t).sin(), -2.0 * scale])
            .unwrap();
        fmu.do_step(t, 1e-3, true).unwrap();
        let mut y = [0.0; 2];
        fmu.get_real(&outputs, &mut y).unwrap();
        out.push(y.map(f64::to_bits));
    }
    out
}

#[test]
fn two_instances_on_two_threads_do_not_interfere() {
    // One import (one loaded copy of the library) shared by both threads, as a tool would.
    let import = import("heli_plant");
    let alone_a = trajectory(&import, "threads_alone_a", 0);
    let alone_b = trajectory(&import, "threads_alone_b", 3);
    assert_ne!(alone_a, alone_b);
    let (together_a, together_b) = std::thread::scope(|s| {
        let a = s.spawn(|| trajectory(&import, "threads_a", 0));
        let b = s.spawn(|| trajectory(&import, "threads_b", 3));
        (a.join().unwrap(), b.join().unwrap())
    });
    assert_eq!(alone_a, together_a);
    assert_eq!(alone_b, together_b);
}

#[test]
fn interleaved_instances_in_one_thread_do_not_interfere() {
    let import = import("heli_plant");
    let alone = trajectory(&import, "interleave_alone", 1);
    let mut first = instantiate(&import, "interleave_1");
    let mut second = instantiate(&import, "interleave_2");
    for fmu in [&mut first, &mut second] {
        fmu.enter_init(0.0, None).unwrap();
        fmu.exit_init().unwrap();
    }
    // Stepping `second` with wild inputs must not change what `first` computes.
    second.set_real(&[vr(&import, "V_p")], &[-24.0]).unwrap();
    for k in 0..100 {
        second.do_step(k as f64 * 1e-3, 1e-3, true).unwrap();
    }
    drop(second);
    drop(first);
    assert_eq!(alone, trajectory(&import, "interleave_again", 1));
}

/// Load the FMU's library with the raw bindings, to call fmi2Instantiate with wrong arguments.
fn raw_binding(import: &Fmi2Import) -> raw::Fmi2Binding {
    let lib = import.archive_path().join("binaries/linux64/heli_plant.so");
    unsafe { raw::Fmi2Binding::new(lib) }.expect("load the shared library")
}

#[test]
fn wrong_guid_or_fmu_type_fail_instantiate_cleanly() {
    let import = import("heli_plant");
    let binding = raw_binding(&import);
    let callbacks = raw::fmi2CallbackFunctions {
        logger: Some(raw::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let guid = CString::new(import.model_description().guid.as_str()).unwrap();
    let wrong_guid = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let name = CString::new("raw_instantiate").unwrap();
    let resources = CString::new("file:///nonexistent").unwrap();
    let instantiate = |guid: &CString, kind| unsafe {
        binding.fmi2Instantiate(
            name.as_ptr(),
            kind,
            guid.as_ptr(),
            resources.as_ptr(),
            &callbacks,
            0,
            1,
        )
    };
    assert!(instantiate(&wrong_guid, raw::fmi2Type_fmi2CoSimulation).is_null());
    assert!(instantiate(&guid, 7).is_null());
    let logged = common::messages("raw_instantiate");
    assert!(logged.iter().any(|r| r.message.contains("fmuGUID")));
    assert!(logged.iter().any(|r| {
        r.message
            .contains("fmuType = 7 is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)")
    }));
    // The plant declares Model Exchange: that interface works too.
    let me = instantiate(&guid, raw::fmi2Type_fmi2ModelExchange);
    assert!(!me.is_null());
    unsafe { binding.fmi2FreeInstance(me) };
    // The right arguments work, and the instance frees cleanly.
    let ok = instantiate(&guid, raw::fmi2Type_fmi2CoSimulation);
    assert!(!ok.is_null());
    unsafe { binding.fmi2FreeInstance(ok) };
    // A null callback structure cannot be reported, but must not crash either.
    let no_callbacks = unsafe {
        binding.fmi2Instantiate(
            name.as_ptr(),
            raw::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            resources.as_ptr(),
            std::ptr::null(),
            0,
            1,
        )
    };
    assert!(no_callbacks.is_null());
}
