//! Every function `export_fmi2!` exports (both interfaces) has exactly the signature of the FMI 2.0 standard's
//! headers, as bindgen translated them in `fmi-sys` (a dev-dependency: the FMU's own build
//! never needs libclang). Each `const` below fails to compile if a parameter or return type
//! differs. The exports are those of the toy model of `tests/toy`.

mod toy;

use fmi::fmi2::binding as std_fmi2;
use fmi2_export::types;

fmi2_export::export_fmi2!(toy::Toy);

const _: std_fmi2::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
const _: std_fmi2::fmi2GetVersionTYPE = Some(fmi2GetVersion);
const _: std_fmi2::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
const _: std_fmi2::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
const _: std_fmi2::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
const _: std_fmi2::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
const _: std_fmi2::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
const _: std_fmi2::fmi2TerminateTYPE = Some(fmi2Terminate);
const _: std_fmi2::fmi2ResetTYPE = Some(fmi2Reset);
const _: std_fmi2::fmi2GetRealTYPE = Some(fmi2GetReal);
const _: std_fmi2::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
const _: std_fmi2::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
const _: std_fmi2::fmi2GetStringTYPE = Some(fmi2GetString);
const _: std_fmi2::fmi2SetRealTYPE = Some(fmi2SetReal);
const _: std_fmi2::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
const _: std_fmi2::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
const _: std_fmi2::fmi2SetStringTYPE = Some(fmi2SetString);
const _: std_fmi2::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
const _: std_fmi2::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
const _: std_fmi2::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
const _: std_fmi2::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
const _: std_fmi2::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
const _: std_fmi2::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
const _: std_fmi2::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
const _: std_fmi2::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
const _: std_fmi2::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
const _: std_fmi2::fmi2DoStepTYPE = Some(fmi2DoStep);
const _: std_fmi2::fmi2CancelStepTYPE = Some(fmi2CancelStep);
const _: std_fmi2::fmi2GetStatusTYPE = Some(fmi2GetStatus);
const _: std_fmi2::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
const _: std_fmi2::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
const _: std_fmi2::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
const _: std_fmi2::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
const _: std_fmi2::fmi2EnterEventModeTYPE = Some(fmi2EnterEventMode);
const _: std_fmi2::fmi2EnterContinuousTimeModeTYPE = Some(fmi2EnterContinuousTimeMode);
const _: std_fmi2::fmi2CompletedIntegratorStepTYPE = Some(fmi2CompletedIntegratorStep);
const _: std_fmi2::fmi2SetTimeTYPE = Some(fmi2SetTime);
const _: std_fmi2::fmi2SetContinuousStatesTYPE = Some(fmi2SetContinuousStates);
const _: std_fmi2::fmi2GetDerivativesTYPE = Some(fmi2GetDerivatives);
const _: std_fmi2::fmi2GetEventIndicatorsTYPE = Some(fmi2GetEventIndicators);
const _: std_fmi2::fmi2GetContinuousStatesTYPE = Some(fmi2GetContinuousStates);
const _: std_fmi2::fmi2GetNominalsOfContinuousStatesTYPE = Some(fmi2GetNominalsOfContinuousStates);

/// fmi2NewDiscreteStates takes a pointer to fmi2EventInfo, a distinct nominal type in each
/// crate: the function with our struct, and the two structs field by field.
#[test]
fn new_discrete_states_signature_and_event_info_layout_match_the_standard() {
    type Ours = unsafe extern "C" fn(
        std_fmi2::fmi2Component,
        *mut types::fmi2EventInfo,
    ) -> std_fmi2::fmi2Status;
    let _: Ours = fmi2NewDiscreteStates;
    use std::mem::{align_of, offset_of, size_of};
    type Theirs = std_fmi2::fmi2EventInfo;
    type Mine = types::fmi2EventInfo;
    assert_eq!(size_of::<Theirs>(), size_of::<Mine>());
    assert_eq!(align_of::<Theirs>(), align_of::<Mine>());
    assert_eq!(
        offset_of!(Theirs, newDiscreteStatesNeeded),
        offset_of!(Mine, newDiscreteStatesNeeded)
    );
    assert_eq!(
        offset_of!(Theirs, terminateSimulation),
        offset_of!(Mine, terminateSimulation)
    );
    assert_eq!(
        offset_of!(Theirs, nominalsOfContinuousStatesChanged),
        offset_of!(Mine, nominalsOfContinuousStatesChanged)
    );
    assert_eq!(
        offset_of!(Theirs, valuesOfContinuousStatesChanged),
        offset_of!(Mine, valuesOfContinuousStatesChanged)
    );
    assert_eq!(
        offset_of!(Theirs, nextEventTimeDefined),
        offset_of!(Mine, nextEventTimeDefined)
    );
    assert_eq!(
        offset_of!(Theirs, nextEventTime),
        offset_of!(Mine, nextEventTime)
    );
    let theirs = Theirs {
        newDiscreteStatesNeeded: 0,
        terminateSimulation: 0,
        nominalsOfContinuousStatesChanged: 0,
        valuesOfContinuousStatesChanged: 0,
        nextEventTimeDefined: 0,
        nextEventTime: 0.0,
    };
    let mine = Mine {
        newDiscreteStatesNeeded: theirs.newDiscreteStatesNeeded,
        terminateSimulation: theirs.terminateSimulation,
        nominalsOfContinuousStatesChanged: theirs.nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged: theirs.valuesOfContinuousStatesChanged,
        nextEventTimeDefined: theirs.nextEventTimeDefined,
        nextEventTime: theirs.nextEventTime,
    };
    assert_eq!(mine, Mine::default());
}

/// fmi2Instantiate takes a pointer to the callback struct, which is a distinct nominal type in
/// each crate: check the function with our struct in place of the standard's, and the two
/// structs field by field (offsets, sizes and field types).
#[test]
fn instantiate_signature_and_callback_layout_match_the_standard() {
    type Ours = unsafe extern "C" fn(
        std_fmi2::fmi2String,
        std_fmi2::fmi2Type,
        std_fmi2::fmi2String,
        std_fmi2::fmi2String,
        *const types::fmi2CallbackFunctions,
        std_fmi2::fmi2Boolean,
        std_fmi2::fmi2Boolean,
    ) -> std_fmi2::fmi2Component;
    let _: Ours = fmi2Instantiate;

    use std::mem::{offset_of, size_of};
    type Theirs = std_fmi2::fmi2CallbackFunctions;
    type Mine = types::fmi2CallbackFunctions;
    assert_eq!(size_of::<Theirs>(), size_of::<Mine>());
    assert_eq!(std::mem::align_of::<Theirs>(), std::mem::align_of::<Mine>());
    assert_eq!(offset_of!(Theirs, logger), offset_of!(Mine, logger));
    assert_eq!(
        offset_of!(Theirs, allocateMemory),
        offset_of!(Mine, allocateMemory)
    );
    assert_eq!(offset_of!(Theirs, freeMemory), offset_of!(Mine, freeMemory));
    assert_eq!(
        offset_of!(Theirs, stepFinished),
        offset_of!(Mine, stepFinished)
    );
    assert_eq!(
        offset_of!(Theirs, componentEnvironment),
        offset_of!(Mine, componentEnvironment)
    );
    // The field types themselves: a value of theirs must be assignable to ours.
    let theirs = Theirs {
        logger: Some(std_fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let mine = Mine {
        logger: theirs.logger,
        allocateMemory: theirs.allocateMemory,
        freeMemory: theirs.freeMemory,
        stepFinished: theirs.stepFinished,
        componentEnvironment: theirs.componentEnvironment,
    };
    assert!(mine.logger.is_some());
}

#[test]
fn status_and_type_constants_match_the_standard() {
    assert_eq!(types::FMI2_OK, std_fmi2::fmi2Status_fmi2OK);
    assert_eq!(types::FMI2_WARNING, std_fmi2::fmi2Status_fmi2Warning);
    assert_eq!(types::FMI2_DISCARD, std_fmi2::fmi2Status_fmi2Discard);
    assert_eq!(types::FMI2_ERROR, std_fmi2::fmi2Status_fmi2Error);
    assert_eq!(types::FMI2_FATAL, std_fmi2::fmi2Status_fmi2Fatal);
    assert_eq!(types::FMI2_PENDING, std_fmi2::fmi2Status_fmi2Pending);
    assert_eq!(
        types::FMI2_CO_SIMULATION,
        std_fmi2::fmi2Type_fmi2CoSimulation
    );
    assert_eq!(
        types::FMI2_MODEL_EXCHANGE,
        std_fmi2::fmi2Type_fmi2ModelExchange
    );
    assert_eq!(
        types::FMI2_DO_STEP_STATUS,
        std_fmi2::fmi2StatusKind_fmi2DoStepStatus
    );
    assert_eq!(
        types::FMI2_PENDING_STATUS,
        std_fmi2::fmi2StatusKind_fmi2PendingStatus
    );
    assert_eq!(
        types::FMI2_LAST_SUCCESSFUL_TIME,
        std_fmi2::fmi2StatusKind_fmi2LastSuccessfulTime
    );
    assert_eq!(
        types::FMI2_TERMINATED,
        std_fmi2::fmi2StatusKind_fmi2Terminated
    );
}
