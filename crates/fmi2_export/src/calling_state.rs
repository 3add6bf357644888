//! The FMI 2.0 calling-sequence state machines of Co-Simulation (standard, section 4.2.4) and
//! Model Exchange (section 3.2.3): the states an instance can be in, and for each function and
//! interface the states it may be called in. This table is the only place the calling sequence
//! is defined; `Instance` consults it on entry to every function. An instance's interface is
//! fixed by the `fmuType` of `fmi2Instantiate`.

/// The interface an instance was instantiated for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

impl Interface {
    pub fn name(self) -> &'static str {
        match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "Co-Simulation",
        }
    }
}

/// State of one instance. The numeric codes are part of the serialized FMU-state format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum CallingState {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 3,
    StepFailed = 4,
    StepCanceled = 5,
    Terminated = 6,
    /// Entered whenever a function returns fmi2Error. Only diagnostics (`fmi2Get*`),
    /// `fmi2SetFMUstate` (to recover), `fmi2Reset` and `fmi2FreeInstance` are allowed.
    Error = 7,
    /// Entered after an internal failure (a caught panic). Only `fmi2FreeInstance` is allowed.
    Fatal = 8,
    /// Model Exchange: after initialization and after fmi2EnterEventMode.
    EventMode = 9,
    /// Model Exchange: after fmi2EnterContinuousTimeMode, while the importer integrates.
    ContinuousTimeMode = 10,
}

impl CallingState {
    pub const ALL: [CallingState; 10] = [
        CallingState::Instantiated,
        CallingState::InitializationMode,
        CallingState::StepComplete,
        CallingState::StepFailed,
        CallingState::StepCanceled,
        CallingState::Terminated,
        CallingState::Error,
        CallingState::Fatal,
        CallingState::EventMode,
        CallingState::ContinuousTimeMode,
    ];

    pub fn from_code(code: u8) -> Option<CallingState> {
        Self::ALL.into_iter().find(|s| *s as u8 == code)
    }

    pub fn name(self) -> &'static str {
        match self {
            CallingState::Instantiated => "Instantiated",
            CallingState::InitializationMode => "InitializationMode",
            CallingState::StepComplete => "StepComplete",
            CallingState::StepFailed => "StepFailed",
            CallingState::StepCanceled => "StepCanceled",
            CallingState::Terminated => "Terminated",
            CallingState::Error => "Error",
            CallingState::Fatal => "Fatal",
            CallingState::EventMode => "EventMode",
            CallingState::ContinuousTimeMode => "ContinuousTimeMode",
        }
    }

    /// Can an instance of `interface` be in this state? (Checked when an FMU state is
    /// deserialized: a Co-Simulation state cannot be restored into a Model Exchange instance.)
    pub const fn belongs_to(self, interface: Interface) -> bool {
        match self {
            StepComplete | StepFailed | StepCanceled => {
                matches!(interface, Interface::CoSimulation)
            }
            EventMode | ContinuousTimeMode => matches!(interface, Interface::ModelExchange),
            _ => true,
        }
    }

    const fn bit(self) -> u16 {
        1 << (self as u8)
    }
}

/// A set of calling states, as a bit mask.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateSet(u16);

impl StateSet {
    pub const fn of(states: &[CallingState]) -> StateSet {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i].bit();
            i += 1;
        }
        StateSet(bits)
    }

    /// The states for which `keep` holds.
    pub fn all_where(keep: impl Fn(CallingState) -> bool) -> StateSet {
        let mut bits = 0;
        for s in CallingState::ALL {
            if keep(s) {
                bits |= s.bit();
            }
        }
        StateSet(bits)
    }

    #[inline]
    pub fn contains(self, state: CallingState) -> bool {
        self.0 & state.bit() != 0
    }

    /// The states of this set an instance of `interface` can be in.
    const fn only(self, interface: Interface) -> StateSet {
        let mut bits = 0;
        let mut i = 0;
        while i < CallingState::ALL.len() {
            if CallingState::ALL[i].belongs_to(interface) {
                bits |= CallingState::ALL[i].bit();
            }
            i += 1;
        }
        StateSet(self.0 & bits)
    }
}

use CallingState::*;

/// Every state in which the instance exists and is not broken (a state of the other
/// interface never occurs, so one set serves both).
const ALIVE: StateSet = StateSet::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
const READABLE: StateSet = StateSet::of(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
const STATUS_QUERY: StateSet = StateSet::of(&[StepComplete, StepFailed, Terminated]);
/// Model Exchange, section 3.2.3: fmi2GetDerivatives and fmi2GetNominalsOfContinuousStates
/// are not available during initialization; the other readers are.
const ME_DERIVATIVES: StateSet = StateSet::of(&[EventMode, ContinuousTimeMode, Terminated, Error]);

/// The FMI functions that take an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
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
}

impl Function {
    /// Every function, in declaration order.
    pub const ALL: [Function; 41] = [
        Function::SetDebugLogging,
        Function::FreeInstance,
        Function::SetupExperiment,
        Function::EnterInitializationMode,
        Function::ExitInitializationMode,
        Function::Terminate,
        Function::Reset,
        Function::GetReal,
        Function::GetInteger,
        Function::GetBoolean,
        Function::GetString,
        Function::SetReal,
        Function::SetInteger,
        Function::SetBoolean,
        Function::SetString,
        Function::GetFMUstate,
        Function::SetFMUstate,
        Function::FreeFMUstate,
        Function::SerializedFMUstateSize,
        Function::SerializeFMUstate,
        Function::DeSerializeFMUstate,
        Function::GetDirectionalDerivative,
        Function::SetRealInputDerivatives,
        Function::GetRealOutputDerivatives,
        Function::DoStep,
        Function::CancelStep,
        Function::GetStatus,
        Function::GetRealStatus,
        Function::GetIntegerStatus,
        Function::GetBooleanStatus,
        Function::GetStringStatus,
        Function::EnterEventMode,
        Function::NewDiscreteStates,
        Function::EnterContinuousTimeMode,
        Function::CompletedIntegratorStep,
        Function::SetTime,
        Function::SetContinuousStates,
        Function::GetDerivatives,
        Function::GetEventIndicators,
        Function::GetContinuousStates,
        Function::GetNominalsOfContinuousStates,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Function::SetDebugLogging => "fmi2SetDebugLogging",
            Function::FreeInstance => "fmi2FreeInstance",
            Function::SetupExperiment => "fmi2SetupExperiment",
            Function::EnterInitializationMode => "fmi2EnterInitializationMode",
            Function::ExitInitializationMode => "fmi2ExitInitializationMode",
            Function::Terminate => "fmi2Terminate",
            Function::Reset => "fmi2Reset",
            Function::GetReal => "fmi2GetReal",
            Function::GetInteger => "fmi2GetInteger",
            Function::GetBoolean => "fmi2GetBoolean",
            Function::GetString => "fmi2GetString",
            Function::SetReal => "fmi2SetReal",
            Function::SetInteger => "fmi2SetInteger",
            Function::SetBoolean => "fmi2SetBoolean",
            Function::SetString => "fmi2SetString",
            Function::GetFMUstate => "fmi2GetFMUstate",
            Function::SetFMUstate => "fmi2SetFMUstate",
            Function::FreeFMUstate => "fmi2FreeFMUstate",
            Function::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            Function::SerializeFMUstate => "fmi2SerializeFMUstate",
            Function::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            Function::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Function::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Function::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Function::DoStep => "fmi2DoStep",
            Function::CancelStep => "fmi2CancelStep",
            Function::GetStatus => "fmi2GetStatus",
            Function::GetRealStatus => "fmi2GetRealStatus",
            Function::GetIntegerStatus => "fmi2GetIntegerStatus",
            Function::GetBooleanStatus => "fmi2GetBooleanStatus",
            Function::GetStringStatus => "fmi2GetStringStatus",
            Function::EnterEventMode => "fmi2EnterEventMode",
            Function::NewDiscreteStates => "fmi2NewDiscreteStates",
            Function::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            Function::CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            Function::SetTime => "fmi2SetTime",
            Function::SetContinuousStates => "fmi2SetContinuousStates",
            Function::GetDerivatives => "fmi2GetDerivatives",
            Function::GetEventIndicators => "fmi2GetEventIndicators",
            Function::GetContinuousStates => "fmi2GetContinuousStates",
            Function::GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
        }
    }

    /// The interface this function belongs to (None: common to both).
    pub const fn interface(self) -> Option<Interface> {
        match self {
            Function::SetRealInputDerivatives
            | Function::GetRealOutputDerivatives
            | Function::DoStep
            | Function::CancelStep
            | Function::GetStatus
            | Function::GetRealStatus
            | Function::GetIntegerStatus
            | Function::GetBooleanStatus
            | Function::GetStringStatus => Some(Interface::CoSimulation),
            Function::EnterEventMode
            | Function::NewDiscreteStates
            | Function::EnterContinuousTimeMode
            | Function::CompletedIntegratorStep
            | Function::SetTime
            | Function::SetContinuousStates
            | Function::GetDerivatives
            | Function::GetEventIndicators
            | Function::GetContinuousStates
            | Function::GetNominalsOfContinuousStates => Some(Interface::ModelExchange),
            _ => None,
        }
    }

    /// The states in which the standard allows this function for an instance of `interface`
    /// (empty for a function of the other interface). Every call checks it, so it is a table,
    /// [`Self::rule`] evaluated at compile time.
    #[inline]
    pub fn allowed_in(self, interface: Interface) -> StateSet {
        ALLOWED[interface as usize][self as usize]
    }

    /// The calling-sequence rule of this function for an instance of `interface`.
    const fn rule(self, interface: Interface) -> StateSet {
        let me = matches!(interface, Interface::ModelExchange);
        match self.interface() {
            Some(Interface::ModelExchange) if !me => return StateSet::of(&[]),
            Some(Interface::CoSimulation) if me => return StateSet::of(&[]),
            _ => {}
        }
        let states = match self {
            Function::FreeInstance => StateSet::of(&CallingState::ALL),
            Function::SetDebugLogging | Function::Reset => ALIVE,
            Function::SetupExperiment | Function::EnterInitializationMode => {
                StateSet::of(&[Instantiated])
            }
            Function::ExitInitializationMode => StateSet::of(&[InitializationMode]),
            // Section 3.2.3: from Event Mode or Continuous-Time Mode.
            Function::Terminate if me => StateSet::of(&[EventMode, ContinuousTimeMode]),
            // FMI 2.0, section 4.2.4: not from stepCanceled (only fmi2Reset or fmi2FreeInstance).
            Function::Terminate => StateSet::of(&[StepComplete, StepFailed]),
            Function::GetReal
            | Function::GetInteger
            | Function::GetBoolean
            | Function::GetString
            | Function::GetDirectionalDerivative
            | Function::GetRealOutputDerivatives => READABLE,
            // Which variables may be set in which state is `Instance::settable`'s business.
            Function::SetReal
            | Function::SetInteger
            | Function::SetBoolean
            | Function::SetString
                if me =>
            {
                StateSet::of(&[
                    Instantiated,
                    InitializationMode,
                    EventMode,
                    ContinuousTimeMode,
                ])
            }
            Function::SetReal
            | Function::SetInteger
            | Function::SetBoolean
            | Function::SetString
            | Function::SetRealInputDerivatives => {
                StateSet::of(&[Instantiated, InitializationMode, StepComplete])
            }
            Function::GetFMUstate
            | Function::SetFMUstate
            | Function::FreeFMUstate
            | Function::SerializedFMUstateSize
            | Function::SerializeFMUstate
            | Function::DeSerializeFMUstate => ALIVE,
            Function::DoStep => StateSet::of(&[StepComplete]),
            // We never return fmi2Pending, so there is never a step in progress to cancel.
            Function::CancelStep => StateSet::of(&[]),
            Function::GetStatus
            | Function::GetRealStatus
            | Function::GetIntegerStatus
            | Function::GetBooleanStatus
            | Function::GetStringStatus => STATUS_QUERY,
            Function::EnterEventMode | Function::SetTime => {
                StateSet::of(&[EventMode, ContinuousTimeMode])
            }
            Function::NewDiscreteStates | Function::EnterContinuousTimeMode => {
                StateSet::of(&[EventMode])
            }
            Function::CompletedIntegratorStep | Function::SetContinuousStates => {
                StateSet::of(&[ContinuousTimeMode])
            }
            Function::GetEventIndicators | Function::GetContinuousStates => StateSet::of(&[
                InitializationMode,
                EventMode,
                ContinuousTimeMode,
                Terminated,
                Error,
            ]),
            Function::GetDerivatives => ME_DERIVATIVES,
            Function::GetNominalsOfContinuousStates => StateSet::of(&[
                Instantiated,
                EventMode,
                ContinuousTimeMode,
                Terminated,
                Error,
            ]),
        };
        states.only(interface)
    }
}

/// [`Function::rule`] of every function (by declaration order) for each interface (by
/// declaration order of `Interface`).
const ALLOWED: [[StateSet; Function::ALL.len()]; 2] = {
    let mut table = [[StateSet(0); Function::ALL.len()]; 2];
    let mut f = 0;
    while f < Function::ALL.len() {
        let function = Function::ALL[f];
        // A build error if `Function::ALL` is not in declaration order.
        assert!(function as usize == f);
        table[Interface::ModelExchange as usize][function as usize] =
            function.rule(Interface::ModelExchange);
        table[Interface::CoSimulation as usize][function as usize] =
            function.rule(Interface::CoSimulation);
        f += 1;
    }
    table
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_codes_round_trip() {
        for s in CallingState::ALL {
            assert_eq!(CallingState::from_code(s as u8), Some(s));
        }
        assert_eq!(CallingState::from_code(0), None);
        assert_eq!(CallingState::from_code(11), None);
    }

    #[test]
    fn do_step_only_after_initialization() {
        for s in CallingState::ALL {
            assert_eq!(
                Function::DoStep
                    .allowed_in(Interface::CoSimulation)
                    .contains(s),
                s == StepComplete
            );
            assert!(
                !Function::DoStep
                    .allowed_in(Interface::ModelExchange)
                    .contains(s)
            );
        }
    }

    #[test]
    fn every_allowed_state_belongs_to_the_interface() {
        for interface in [Interface::ModelExchange, Interface::CoSimulation] {
            for f in Function::ALL {
                for s in CallingState::ALL {
                    if f.allowed_in(interface).contains(s) && f != Function::FreeInstance {
                        assert!(s.belongs_to(interface), "{} in {}", f.name(), s.name());
                    }
                }
            }
        }
    }

    #[test]
    fn model_exchange_sequence() {
        let me = Interface::ModelExchange;
        assert!(
            Function::ExitInitializationMode
                .allowed_in(me)
                .contains(InitializationMode)
        );
        assert!(
            Function::SetContinuousStates
                .allowed_in(me)
                .contains(ContinuousTimeMode)
        );
        assert!(
            !Function::SetContinuousStates
                .allowed_in(me)
                .contains(EventMode)
        );
        assert!(
            Function::NewDiscreteStates
                .allowed_in(me)
                .contains(EventMode)
        );
        assert!(
            !Function::GetDerivatives
                .allowed_in(me)
                .contains(InitializationMode)
        );
        assert!(
            Function::GetNominalsOfContinuousStates
                .allowed_in(me)
                .contains(Instantiated)
        );
        assert!(
            Function::Terminate
                .allowed_in(me)
                .contains(ContinuousTimeMode)
        );
        assert!(
            !Function::Terminate
                .allowed_in(Interface::CoSimulation)
                .contains(EventMode)
        );
    }
}
