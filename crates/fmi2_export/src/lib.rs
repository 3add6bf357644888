//! The FMI 2.0 export layer (Co-Simulation and Model Exchange, in one binary), generic over a
//! [`Model`](fmu_model::Model) and knowing nothing of any particular model:
//!
//! - [`types`]: the C types of the standard's headers (no bindgen needed to build an FMU);
//! - [`calling_state`]: the calling-sequence state machines of both interfaces, one table;
//! - [`error`]: why a call is refused, and the one mapping of errors to `fmi2Status`;
//! - [`logger`]: messages to the importer's logger callback, by category;
//! - [`handles`]: the opaque tokens that importers hold instead of addresses;
//! - [`snapshot`]: FMU states and their serialized byte format;
//! - [`user_memory`]: reading and writing through an importer's pointer without trusting it;
//! - [`instance`]: one instance: value-reference dispatch, experiment bookkeeping, FMU states;
//! - [`model_exchange`]: the Model Exchange methods of an instance and the directional
//!   derivatives;
//! - [`exports`], [`exports_me`]: the bodies of the exported C functions (the only FFI), which
//!   [`export_fmi2!`] turns into the symbols of one model's shared library.
//!
//! One shared library per model: `export_fmi2!(MyModel);` in a `cdylib` crate exports the 43
//! functions of `fmi2Functions.h` (common, Co-Simulation and Model Exchange) for `MyModel`, and
//! nothing else. Which interfaces an instance may use follows the model description
//! (`ModelInfo::model_exchange`).
//!
//! The FMI 3.0 layer (`fmi3_export`) drives the same [`instance::Instance`] through
//! [`exports::with_instance_checked`] and calls the bodies here for the functions FMI 3.0 did not
//! change, so that what both standards share (the value checks, FMU states, handles, the panic
//! barrier) is written once; the instance's [`logger::Logger`] has a sink for either standard's
//! callback.

pub mod access;
pub mod calling_state;
pub mod error;
pub mod exports;
pub mod exports_me;
pub mod handles;
pub mod instance;
pub mod logger;
pub mod model_exchange;
pub mod snapshot;
pub mod types;
pub mod user_memory;

pub use error::Fmi2Error;
pub use exports::InstanceTable;

/// Exports the FMI 2.0 C functions (both interfaces) for the model type `$model` (which
/// implements [`fmu_model::Model`]). Use it once, at the root of the `cdylib` crate of one
/// FMU: the functions are `#[no_mangle]` symbols named as the standard requires.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        /// The live instances of this FMU.
        static INSTANCES: $crate::InstanceTable<$model> = $crate::InstanceTable::new();

        mod fmi2_symbols {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::INSTANCES;
            use $crate::calling_state::Function;
            use $crate::exports as x;
            use $crate::exports_me as me;
            use $crate::types::*;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
                x::get_types_platform()
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
                x::get_version()
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                instanceName: fmi2String,
                fmuType: fmi2Type,
                fmuGUID: fmi2String,
                _fmuResourceLocation: fmi2String,
                functions: *const fmi2CallbackFunctions,
                _visible: fmi2Boolean,
                loggingOn: fmi2Boolean,
            ) -> fmi2Component {
                unsafe {
                    x::instantiate(
                        &INSTANCES,
                        instanceName,
                        fmuType,
                        fmuGUID,
                        functions,
                        loggingOn,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { x::free_instance(&INSTANCES, c) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                loggingOn: fmi2Boolean,
                nCategories: usize,
                categories: *const fmi2String,
            ) -> fmi2Status {
                unsafe { x::set_debug_logging(&INSTANCES, c, loggingOn, nCategories, categories) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                toleranceDefined: fmi2Boolean,
                tolerance: fmi2Real,
                startTime: fmi2Real,
                stopTimeDefined: fmi2Boolean,
                stopTime: fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    x::setup_experiment(
                        &INSTANCES,
                        c,
                        toleranceDefined,
                        tolerance,
                        startTime,
                        stopTimeDefined,
                        stopTime,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { x::enter_initialization_mode(&INSTANCES, c) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { x::exit_initialization_mode(&INSTANCES, c) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                unsafe { x::terminate(&INSTANCES, c) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                unsafe { x::reset(&INSTANCES, c) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    x::get_values(
                        &INSTANCES,
                        c,
                        Function::GetReal,
                        vr,
                        nvr,
                        value,
                        |i, v, o| i.get_real(v, o),
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe {
                    x::get_values(
                        &INSTANCES,
                        c,
                        Function::GetInteger,
                        vr,
                        nvr,
                        value,
                        |i, v, o| i.get_integer(v, o),
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe {
                    x::get_values(
                        &INSTANCES,
                        c,
                        Function::GetBoolean,
                        vr,
                        nvr,
                        value,
                        |i, v, o| i.get_boolean(v, o),
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2String,
            ) -> fmi2Status {
                unsafe {
                    x::string_values(
                        &INSTANCES,
                        c,
                        Function::GetString,
                        vr,
                        nvr,
                        value as *const fmi2String,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    x::set_values(
                        &INSTANCES,
                        c,
                        Function::SetReal,
                        vr,
                        nvr,
                        value,
                        |i, v, s| i.set_real(v, s),
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe {
                    x::set_values(
                        &INSTANCES,
                        c,
                        Function::SetInteger,
                        vr,
                        nvr,
                        value,
                        |i, v, s| i.set_integer(v, s),
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe {
                    x::set_values(
                        &INSTANCES,
                        c,
                        Function::SetBoolean,
                        vr,
                        nvr,
                        value,
                        |i, v, s| i.set_boolean(v, s),
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2String,
            ) -> fmi2Status {
                unsafe { x::string_values(&INSTANCES, c, Function::SetString, vr, nvr, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                FMUstate: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { x::get_fmu_state(&INSTANCES, c, FMUstate) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                FMUstate: fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { x::set_fmu_state(&INSTANCES, c, FMUstate) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                FMUstate: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { x::free_fmu_state(&INSTANCES, c, FMUstate) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                FMUstate: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                unsafe { x::serialized_fmu_state_size(&INSTANCES, c, FMUstate, size) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                FMUstate: fmi2FMUstate,
                serializedState: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { x::serialize_fmu_state(&INSTANCES, c, FMUstate, serializedState, size) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                serializedState: *const fmi2Byte,
                size: usize,
                FMUstate: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { x::deserialize_fmu_state(&INSTANCES, c, serializedState, size, FMUstate) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                vUnknown_ref: *const fmi2ValueReference,
                nUnknown: usize,
                vKnown_ref: *const fmi2ValueReference,
                nKnown: usize,
                dvKnown: *const fmi2Real,
                dvUnknown: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    me::get_directional_derivative(
                        &INSTANCES,
                        c,
                        vUnknown_ref,
                        nUnknown,
                        vKnown_ref,
                        nKnown,
                        dvKnown,
                        dvUnknown,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { x::unsupported(&INSTANCES, c, Function::SetRealInputDerivatives) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { x::unsupported(&INSTANCES, c, Function::GetRealOutputDerivatives) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                currentCommunicationPoint: fmi2Real,
                communicationStepSize: fmi2Real,
                _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
            ) -> fmi2Status {
                unsafe {
                    x::do_step(
                        &INSTANCES,
                        c,
                        currentCommunicationPoint,
                        communicationStepSize,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                unsafe { x::unsupported(&INSTANCES, c, Function::CancelStep) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2Status,
            ) -> fmi2Status {
                unsafe { x::get_other_status(&INSTANCES, c, Function::GetStatus, s, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { x::get_real_status(&INSTANCES, c, s, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { x::get_other_status(&INSTANCES, c, Function::GetIntegerStatus, s, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { x::get_boolean_status(&INSTANCES, c, s, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { x::get_other_status(&INSTANCES, c, Function::GetStringStatus, s, value) }
            }

            // Model Exchange

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
                unsafe { me::mode_change(&INSTANCES, c, Function::EnterEventMode) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: fmi2Component,
                fmi2eventInfo: *mut fmi2EventInfo,
            ) -> fmi2Status {
                unsafe { me::new_discrete_states(&INSTANCES, c, fmi2eventInfo) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
                unsafe { me::mode_change(&INSTANCES, c, Function::EnterContinuousTimeMode) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: fmi2Component,
                noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
                enterEventMode: *mut fmi2Boolean,
                terminateSimulation: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe {
                    me::completed_integrator_step(
                        &INSTANCES,
                        c,
                        noSetFMUStatePriorToCurrentPoint,
                        enterEventMode,
                        terminateSimulation,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
                unsafe { me::set_time(&INSTANCES, c, time) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: fmi2Component,
                x: *const fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe { me::set_continuous_states(&INSTANCES, c, x, nx) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: fmi2Component,
                derivatives: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe {
                    me::state_vector(&INSTANCES, c, Function::GetDerivatives, derivatives, nx)
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: fmi2Component,
                eventIndicators: *mut fmi2Real,
                ni: usize,
            ) -> fmi2Status {
                unsafe { me::get_event_indicators(&INSTANCES, c, eventIndicators, ni) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: fmi2Component,
                x: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe { me::state_vector(&INSTANCES, c, Function::GetContinuousStates, x, nx) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: fmi2Component,
                x_nominal: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe {
                    me::state_vector(
                        &INSTANCES,
                        c,
                        Function::GetNominalsOfContinuousStates,
                        x_nominal,
                        nx,
                    )
                }
            }
        }
        pub use fmi2_symbols::*;
    };
}
