//! The bodies of the exported C functions of FMI 2.0 Model Exchange (`fmi2Functions.h`,
//! section 3.2) and of fmi2GetDirectionalDerivative, in the manner of `exports.rs`: the
//! instance found behind the handle, the calling state checked against the one table, every
//! pointer argument checked and converted, then [`Instance`](crate::instance::Instance) does
//! the work; an error is logged and becomes the status, and no panic crosses the C boundary.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use fmu_model::{Model, Number};

use crate::calling_state::Function;
use crate::exports::{
    InstanceTable, c_slice, c_slice_mut, ok, unsupported, with_instance, write_out,
};
use crate::types::*;

/// Functions without arguments beyond the instance: fmi2EnterEventMode,
/// fmi2EnterContinuousTimeMode.
pub unsafe fn mode_change<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    function: Function,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, function, true, |inst| {
            inst.logger().call(|| format!("{}()", function.name()));
            match function {
                Function::EnterContinuousTimeMode => inst.enter_continuous_time_mode(),
                _ => inst.enter_event_mode(),
            }
            .map(ok)
        })
    }
}

pub unsafe fn new_discrete_states<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    let f = Function::NewDiscreteStates;
    unsafe {
        with_instance(table, c, f, true, |inst| {
            inst.logger().call(|| format!("{}()", f.name()));
            let info = inst.new_discrete_states()?;
            write_out(event_info, info, "fmi2eventInfo").map(ok)
        })
    }
}

pub unsafe fn completed_integrator_step<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    _no_set_fmu_state_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    let f = Function::CompletedIntegratorStep;
    unsafe {
        with_instance(table, c, f, true, |inst| {
            inst.logger().call(|| format!("{}()", f.name()));
            let (event, terminate) = inst.completed_integrator_step()?;
            let flag = |b: bool| if b { FMI2_TRUE } else { FMI2_FALSE };
            write_out(enter_event_mode, flag(event), "enterEventMode")?;
            write_out(terminate_simulation, flag(terminate), "terminateSimulation").map(ok)
        })
    }
}

pub unsafe fn set_time<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    time: fmi2Real,
) -> fmi2Status {
    let f = Function::SetTime;
    unsafe {
        with_instance(table, c, f, true, |inst| {
            inst.logger()
                .call(|| format!("{}(time={})", f.name(), Number(time)));
            inst.set_time(time).map(ok)
        })
    }
}

pub unsafe fn set_continuous_states<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    let f = Function::SetContinuousStates;
    unsafe {
        with_instance(table, c, f, true, |inst| {
            inst.check_nx(nx)?;
            let x = c_slice(x, nx, "x[]")?;
            inst.logger().call(|| format!("{}(x={x:?})", f.name()));
            inst.set_continuous_states(x).map(ok)
        })
    }
}

/// fmi2GetDerivatives, fmi2GetContinuousStates, fmi2GetNominalsOfContinuousStates: an array of
/// nx Reals out.
pub unsafe fn state_vector<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    function: Function,
    out: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, function, true, |inst| {
            let name = match function {
                Function::GetDerivatives => "derivatives[]",
                Function::GetNominalsOfContinuousStates => "x_nominal[]",
                _ => "x[]",
            };
            inst.check_nx(nx)?;
            let out = c_slice_mut(out, nx, name)?;
            inst.logger()
                .call(|| format!("{}(nx={nx})", function.name()));
            match function {
                Function::GetDerivatives => inst.get_derivatives(out),
                Function::GetNominalsOfContinuousStates => inst.get_nominals(out),
                _ => inst.get_continuous_states(out),
            }
            .map(ok)
        })
    }
}

pub unsafe fn get_event_indicators<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    indicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    let f = Function::GetEventIndicators;
    unsafe {
        with_instance(table, c, f, true, |inst| {
            c_slice_mut(indicators, ni, "eventIndicators[]")?;
            inst.logger().call(|| format!("{}(ni={ni})", f.name()));
            inst.get_event_indicators(ni).map(ok)
        })
    }
}

/// fmi2GetDirectionalDerivative: refused in every state when the model description does not
/// declare it (like the other undeclared capabilities), else checked like any function.
pub unsafe fn get_directional_derivative<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    unknown: *const fmi2ValueReference,
    n_unknown: usize,
    known: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    let f = Function::GetDirectionalDerivative;
    if !M::info().provides_directional_derivative {
        return unsafe { unsupported(table, c, f) };
    }
    unsafe {
        with_instance(table, c, f, true, |inst| {
            let unknowns = c_slice(unknown, n_unknown, "vUnknown_ref[]")?;
            let knowns = c_slice(known, n_known, "vKnown_ref[]")?;
            let seed = c_slice(dv_known, n_known, "dvKnown[]")?;
            let out = c_slice_mut(dv_unknown, n_unknown, "dvUnknown[]")?;
            inst.logger().call(|| {
                format!(
                    "{}(vUnknown_ref={unknowns:?}, vKnown_ref={knowns:?}, dvKnown={seed:?})",
                    f.name()
                )
            });
            inst.directional_derivative(unknowns, knowns, seed, out)
                .map(ok)
        })
    }
}
