//! One FMU instance: value-reference dispatch, experiment bookkeeping and FMU states, generic
//! over the [`Model`]. Arguments arrive here already converted from raw pointers (see
//! `exports.rs`, which also checks the calling state before any method here runs); nothing in
//! this file touches FFI.
//!
//! Every method returns `Result<_, Fmi2Error>`; the exports log the error and turn it into the
//! status (`Instance::fail`).

use fmu_model::{Causality, Diagnostic, Model, Number, VarKind, Variability, VariableInfo};

use crate::access::{self, Access, AccessTable, Kinds};
use crate::calling_state::{CallingState, Function, Interface};
use crate::error::{Fmi2Error, NotSettable, StateUse};
use crate::handles::{self, HandleMap};
use crate::logger::Logger;
use crate::snapshot::{self, Snapshot};
use crate::types::*;

/// Time tolerance for "currentCommunicationPoint equals the current time": importers compute
/// communication points as t0 + n*h or by summing h, which differ by rounding only.
fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

pub struct Instance<M: Model> {
    logger: Logger,
    /// Fixed by the fmuType of fmi2Instantiate.
    pub(crate) interface: Interface,
    pub(crate) state: CallingState,
    pub(crate) model: M,
    pub(crate) time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// Inputs, parameters or (Model Exchange) states or time changed since outputs were last
    /// computed.
    pub(crate) dirty: bool,
    /// The derivative variables (`VariableInfo::computed_derivative`) are current. Only reads
    /// of them refresh them, so a Co-Simulation step, which never reads them, never computes
    /// them; every refresh of the outputs and every step makes them stale.
    derivatives_current: bool,
    /// Model Exchange: the time of the last event (the end of initialization, the last
    /// fmi2EnterContinuousTimeMode, or the time of a restored FMU state), before which an
    /// FMI 3.0 importer may not set the time.
    pub(crate) event_time: f64,
    /// FMU states handed out by this instance and not freed yet (see `handles.rs`: the
    /// `fmi2FMUstate` the importer gets is a token of this map).
    states: HandleMap<Snapshot<M>>,
    /// The model's variables as the getters and setters check them (see `access.rs`).
    access: AccessTable,
}

impl<M: Model> Instance<M> {
    pub fn new(logger: Logger, interface: Interface) -> Self {
        Instance {
            logger,
            interface,
            state: CallingState::Instantiated,
            model: M::new(),
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            dirty: true,
            derivatives_current: false,
            event_time: 0.0,
            states: HandleMap::default(),
            access: AccessTable::new(M::info()),
        }
    }

    pub fn model(&self) -> &M {
        &self.model
    }

    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// The interface fixed at instantiation.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// The current calling state.
    pub fn calling_state(&self) -> CallingState {
        self.state
    }

    /// The current time (the last communication point reached, or the time set in Model
    /// Exchange).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Model Exchange: the time of the last event (see the field).
    pub fn event_time(&self) -> f64 {
        self.event_time
    }

    /// Is `function` allowed in the current state of this instance's interface? (The one
    /// calling-sequence check per call.)
    #[inline]
    pub fn may_call(&self, function: Function) -> bool {
        function.allowed_in(self.interface).contains(self.state)
    }

    /// The error of `function` called where [`Self::may_call`] refused it: a function of the
    /// other interface, or one the current state does not allow.
    pub fn illegal_call(&self, function: Function) -> Fmi2Error {
        match function.interface().filter(|&i| i != self.interface) {
            Some(other) => Fmi2Error::WrongInterface {
                function: other,
                instance: self.interface,
            },
            None => Fmi2Error::IllegalCall(self.state),
        }
    }

    /// [`Self::may_call`] as a result.
    pub fn check_state(&self, function: Function) -> Result<(), Fmi2Error> {
        if self.may_call(function) {
            Ok(())
        } else {
            Err(self.illegal_call(function))
        }
    }

    /// Log `error` as the reason `function` failed and enter the state its status calls for:
    /// Error after fmi2Error, Fatal after fmi2Fatal, unchanged after fmi2Discard.
    pub fn fail(&mut self, function: Function, error: &Fmi2Error) -> fmi2Status {
        self.fail_named(function.name(), error)
    }

    /// [`Self::fail`] for the function called `name`.
    pub fn fail_named(&mut self, name: &str, error: &Fmi2Error) -> fmi2Status {
        let status = error.status();
        let message = format!("{name}: {error}");
        match status {
            FMI2_DISCARD => self.logger.warning(&message),
            FMI2_FATAL => {
                self.logger.fatal(&message);
                self.state = CallingState::Fatal;
            }
            _ => {
                self.logger.error(&message);
                if self.state != CallingState::Fatal {
                    self.state = CallingState::Error;
                }
            }
        }
        status
    }

    /// Look up `vr` for access of one of the `expected` kinds.
    #[inline]
    fn lookup(&self, vr: u32, expected: &[VarKind]) -> Result<&'static VariableInfo, Fmi2Error> {
        let info = M::info();
        // The error is built only for an unknown reference (every value of every get and set
        // passes here).
        let Some(v) = info.variable(vr) else {
            return Err(Fmi2Error::UnknownValueReference {
                vr,
                model: info.model_identifier,
            });
        };
        if !expected.contains(&v.kind) {
            return Err(Fmi2Error::WrongType {
                vr,
                name: v.name,
                kind: v.kind,
                expected: expected[0].as_str(),
            });
        }
        Ok(v)
    }

    /// May `v` be set in the current state? ([`access::settable_in`]; the reason if not.)
    fn settable(&self, v: &'static VariableInfo) -> Result<(), Fmi2Error> {
        let allowed = access::settable_in(self.state, v);
        if allowed {
            return Ok(());
        }
        let why = match (v.causality, v.variability) {
            (Causality::Output | Causality::Local, _) => NotSettable::Computed,
            (Causality::Parameter, Variability::Fixed) => NotSettable::Fixed(self.state),
            _ => NotSettable::State(self.state),
        };
        Err(Fmi2Error::NotSettable { name: v.name, why })
    }

    pub(crate) fn refresh_outputs(&mut self) {
        if !self.dirty {
            return;
        }
        if self.state == CallingState::InitializationMode {
            self.model.reset_states();
        }
        self.model.update_outputs();
        self.dirty = false;
        self.derivatives_current = false;
    }

    /// The outputs and the derivative variables current (before the derivatives are read).
    pub(crate) fn refresh_derivatives(&mut self) {
        self.refresh_outputs();
        if !self.derivatives_current {
            self.model.update_derivatives();
            self.derivatives_current = true;
        }
    }

    /// The shape of the three getters: outputs refreshed once, the derivative variables before
    /// the first of them is read, then every value looked up.
    fn get_values<T>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
        expected: &[VarKind],
        read: impl Fn(&fmu_model::ValuesRef<'_>, usize) -> T,
    ) -> Result<(), Fmi2Error> {
        let kinds = Kinds::of(expected);
        self.refresh_outputs();
        for (&vr, slot) in vrs.iter().zip(out.iter_mut()) {
            let Some(&Access {
                index, derivative, ..
            }) = self.access.get(vr, kinds)
            else {
                return Err(self.unknown_or_wrong_kind(vr, expected));
            };
            if derivative {
                self.refresh_derivatives();
            }
            *slot = read(&self.model.values(), index);
        }
        Ok(())
    }

    /// The error of a value reference the access table refused: [`Self::lookup`]'s.
    #[cold]
    fn unknown_or_wrong_kind(&self, vr: u32, expected: &[VarKind]) -> Fmi2Error {
        self.lookup(vr, expected).err().unwrap_or_else(|| {
            Fmi2Error::Internal(format!(
                "value reference {vr}: the access table and the variable table disagree"
            ))
        })
    }

    /// The shape of the three setters: check everything, then write everything, so that a
    /// rejected call leaves the instance untouched. `accepts` is the value check of the type
    /// (`check`'s verdict without its message); a value it refuses, or one of a variable that
    /// may not be set now, is checked again by `lookup`, `settable` and `check`, whose error is
    /// returned.
    fn set_values<T: Copy>(
        &mut self,
        vrs: &[u32],
        values: &[T],
        expected: &[VarKind],
        accepts: impl Fn(&Access, T) -> bool,
        check: impl Fn(&'static VariableInfo, T) -> Result<(), Fmi2Error>,
        write: impl Fn(&mut M, &Access, T),
    ) -> Result<(), Fmi2Error> {
        // Two passes without allocating (this is on every communication step's path): the
        // second pass repeats the cheap table lookups of the first, which all succeeded.
        let kinds = Kinds::of(expected);
        for (&vr, &value) in vrs.iter().zip(values) {
            match self.access.get(vr, kinds) {
                Some(a) if a.settable_in(self.state) && accepts(a, value) => {}
                _ => {
                    let v = self.lookup(vr, expected)?;
                    self.settable(v)?;
                    check(v, value)?;
                }
            }
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            if let Some(a) = self.access.get(vr, kinds) {
                write(&mut self.model, a, value);
            }
        }
        self.dirty = true;
        Ok(())
    }

    fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            model: self.model.clone(),
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            state: self.state,
            dirty: self.dirty,
        }
    }

    /// Warnings of the model are logged, and make the call return fmi2Warning.
    fn log_diagnostics(&self, diagnostics: &[Diagnostic]) -> fmi2Status {
        let mut status = FMI2_OK;
        for d in diagnostics {
            match d {
                Diagnostic::Warning(msg) => {
                    self.logger
                        .warning(&format!("fmi2ExitInitializationMode: {msg}"));
                    status = FMI2_WARNING;
                }
            }
        }
        status
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), Fmi2Error> {
        self.logger.set_debug_logging(on, categories)
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), Fmi2Error> {
        if !start.is_finite() {
            return Err(Fmi2Error::StartTime(start));
        }
        if let Some(stop) = stop
            && !(stop.is_finite() && stop >= start)
        {
            return Err(Fmi2Error::StopTime { stop, start });
        }
        if let Some(tol) = tolerance {
            self.logger.event(&format!(
                "fmi2SetupExperiment: tolerance {} noted; the integrator's accuracy is fixed (see the documentation)",
                Number(tol)
            ));
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), Fmi2Error> {
        self.state = CallingState::InitializationMode;
        self.dirty = true;
        self.logger.event("entered initialization mode");
        Ok(())
    }

    /// fmi2OK, or fmi2Warning when the model logged warnings.
    pub fn exit_initialization_mode(&mut self) -> Result<fmi2Status, Fmi2Error> {
        let diagnostics = self.model.validate().map_err(Fmi2Error::Model)?;
        self.model.reset_states();
        self.model.update_outputs();
        self.dirty = false;
        self.derivatives_current = false;
        self.time = self.start_time;
        self.event_time = self.start_time;
        self.state = match self.interface {
            Interface::CoSimulation => CallingState::StepComplete,
            Interface::ModelExchange => CallingState::EventMode,
        };
        self.logger
            .event(&format!("initialized at t = {}", Number(self.start_time)));
        Ok(self.log_diagnostics(&diagnostics))
    }

    pub fn terminate(&mut self) -> Result<(), Fmi2Error> {
        self.state = CallingState::Terminated;
        self.logger
            .event(&format!("terminated at t = {}", Number(self.time)));
        Ok(())
    }

    pub fn reset(&mut self) -> Result<(), Fmi2Error> {
        // Back to the freshly instantiated state. The logging settings and the FMU states
        // handed out so far stay: they belong to the importer, not to the simulation.
        self.model = M::new();
        self.state = CallingState::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.dirty = true;
        self.event_time = 0.0;
        self.logger.event("reset to the instantiated state");
        Ok(())
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Fmi2Error> {
        self.get_values(vrs, out, &[VarKind::Real], |values, i| values.real[i])?;
        // Stored values are finite (every write is checked); a computed one may overflow.
        match out.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(Fmi2Error::NonFiniteValue {
                name: M::info().variable(vrs[i]).map_or("?", |v| v.name),
            }),
            None => Ok(()),
        }
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), Fmi2Error> {
        self.get_values(
            vrs,
            out,
            &[VarKind::Integer, VarKind::Enumeration],
            |values, i| values.integer[i],
        )
    }

    /// The Booleans as `T` (`fmi2Boolean` is an int, FMI 3.0's `fmi3Boolean` a C `bool`): 1 for
    /// true, 0 for false.
    pub fn get_boolean<T: From<bool>>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
    ) -> Result<(), Fmi2Error> {
        self.get_values(vrs, out, &[VarKind::Boolean], |values, i| {
            T::from(values.boolean[i])
        })
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Fmi2Error> {
        self.set_values(
            vrs,
            values,
            &[VarKind::Real],
            |a, x| a.accepts_real(x),
            check_real,
            |m, a, x| {
                if a.input {
                    m.write_input_or_state(a.index, x);
                } else {
                    m.values_mut().real[a.index] = x;
                }
            },
        )
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Fmi2Error> {
        self.set_values(
            vrs,
            values,
            &[VarKind::Integer, VarKind::Enumeration],
            |a, x| check_integer(a.info, x).is_ok(),
            check_integer,
            |m, a, x| m.values_mut().integer[a.index] = x,
        )
    }

    /// The Booleans given as `T` (an int or a byte): C convention, any non-zero value is true.
    pub fn set_boolean<T: Copy + Default + PartialEq>(
        &mut self,
        vrs: &[u32],
        values: &[T],
    ) -> Result<(), Fmi2Error> {
        self.set_values(
            vrs,
            values,
            &[VarKind::Boolean],
            |_, _| true,
            |_, _| Ok(()),
            |m, a, x| m.values_mut().boolean[a.index] = x != T::default(),
        )
    }

    /// No model has String variables: any value reference is unknown or of another type.
    pub fn string_access(&self, vrs: &[u32]) -> Result<(), Fmi2Error> {
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => Err(match M::info().variable(vr) {
                Some(v) => Fmi2Error::WrongType {
                    vr,
                    name: v.name,
                    kind: v.kind,
                    expected: "String",
                },
                None => Fmi2Error::UnknownStringReference(vr),
            }),
        }
    }

    /// Is `state` (the value of an importer's `fmi2FMUstate`) a live state of this instance?
    pub fn is_live_state(&self, state: fmi2FMUstate) -> bool {
        self.states.get(handles::token_of(state)).is_some()
    }

    /// A new FMU state holding the current one.
    pub fn new_state(&mut self) -> fmi2FMUstate {
        let snapshot = self.snapshot();
        handles::as_pointer(self.states.insert(snapshot))
    }

    /// The live state `state` overwritten with the current one.
    pub fn overwrite_state(&mut self, state: fmi2FMUstate) -> Result<(), Fmi2Error> {
        let snapshot = self.snapshot();
        let slot = self
            .states
            .get_mut(handles::token_of(state))
            .ok_or(Fmi2Error::UnknownFmuState(StateUse::NullOrLive))?;
        *slot = snapshot;
        Ok(())
    }

    pub fn set_fmu_state(&mut self, state: fmi2FMUstate) -> Result<(), Fmi2Error> {
        let s = self
            .states
            .get(handles::token_of(state))
            .ok_or(Fmi2Error::UnknownFmuState(StateUse::Restore))?
            .clone();
        self.model = s.model;
        self.model.values_restored();
        self.time = s.time;
        self.event_time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.state = s.state;
        self.dirty = s.dirty;
        self.derivatives_current = false;
        Ok(())
    }

    /// Frees the live state `state`.
    pub fn free_state(&mut self, state: fmi2FMUstate) -> Result<(), Fmi2Error> {
        self.states
            .remove(handles::token_of(state))
            .map(|_| ())
            .ok_or(Fmi2Error::UnknownFmuState(StateUse::Free))
    }

    fn serialized(&self, state: fmi2FMUstate) -> Result<Vec<u8>, Fmi2Error> {
        self.states
            .get(handles::token_of(state))
            .map(snapshot::serialize)
            .ok_or(Fmi2Error::UnknownFmuState(StateUse::Serialize))
    }

    pub fn serialized_size(&self, state: fmi2FMUstate) -> Result<usize, Fmi2Error> {
        Ok(self.serialized(state)?.len())
    }

    /// The serialized bytes of `state`, for a buffer of `size` bytes (which must be exactly
    /// what fmi2SerializedFMUstateSize said).
    pub fn serialize(&self, state: fmi2FMUstate, size: usize) -> Result<Vec<u8>, Fmi2Error> {
        let bytes = self.serialized(state)?;
        if size != bytes.len() {
            return Err(Fmi2Error::BufferSize {
                given: size,
                needed: bytes.len(),
            });
        }
        Ok(bytes)
    }

    /// The state serialized in `buffer`, as a new FMU state (`into` = None) or in place of the
    /// live state `into`; a refused buffer changes nothing.
    pub fn deserialize(
        &mut self,
        buffer: &[u8],
        into: Option<fmi2FMUstate>,
    ) -> Result<fmi2FMUstate, Fmi2Error> {
        if let Some(state) = into
            && !self.is_live_state(state)
        {
            return Err(Fmi2Error::UnknownFmuState(StateUse::NullOrLive));
        }
        let snapshot = snapshot::deserialize::<M>(buffer)?;
        if !snapshot.state.belongs_to(self.interface) {
            return Err(Fmi2Error::StateOfOtherInterface {
                state: snapshot.state,
                instance: self.interface,
            });
        }
        match into {
            Some(state) => {
                if let Some(slot) = self.states.get_mut(handles::token_of(state)) {
                    *slot = snapshot;
                }
                Ok(state)
            }
            None => Ok(handles::as_pointer(self.states.insert(snapshot))),
        }
    }

    pub fn do_step(&mut self, time: f64, step: f64) -> Result<(), Fmi2Error> {
        if !time.is_finite() || !same_time(time, self.time) {
            return Err(Fmi2Error::NotCurrentTime {
                given: time,
                current: self.time,
            });
        }
        if !(step.is_finite() && step > 0.0) {
            return Err(Fmi2Error::StepSize(step));
        }
        let end = time + step;
        if let Some(stop) = self.stop_time
            && end > stop
            && !same_time(end, stop)
        {
            return Err(Fmi2Error::PastStopTime { end, stop });
        }
        self.model
            .do_step(time, step)
            .map_err(|reason| Fmi2Error::StepFailed { time, reason })?;
        // Model::do_step may leave the outputs and the derivatives stale: they are refreshed
        // when read (an importer usually sets new inputs first, which would make them stale
        // again anyway).
        self.dirty = true;
        self.time = end;
        Ok(())
    }

    pub fn get_real_status(&self, kind: fmi2StatusKind) -> Result<f64, Fmi2Error> {
        match kind {
            FMI2_LAST_SUCCESSFUL_TIME => Ok(self.time),
            FMI2_DO_STEP_STATUS | FMI2_PENDING_STATUS | FMI2_TERMINATED => {
                Err(Fmi2Error::StatusNotAvailable {
                    kind,
                    why: "is not a Real status",
                })
            }
            _ => Err(Fmi2Error::UnknownStatusKind(kind)),
        }
    }

    pub fn get_boolean_status(&self, kind: fmi2StatusKind) -> Result<fmi2Boolean, Fmi2Error> {
        match kind {
            // The model never asks the master to stop.
            FMI2_TERMINATED => Ok(FMI2_FALSE),
            FMI2_DO_STEP_STATUS | FMI2_PENDING_STATUS | FMI2_LAST_SUCCESSFUL_TIME => {
                Err(Fmi2Error::StatusNotAvailable {
                    kind,
                    why: "is not a Boolean status",
                })
            }
            _ => Err(Fmi2Error::UnknownStatusKind(kind)),
        }
    }

    /// `fmi2GetStatus`, `fmi2GetIntegerStatus`, `fmi2GetStringStatus`: fmi2DoStep is synchronous
    /// and never returns fmi2Pending, so there is no asynchronous status to report.
    pub fn get_other_status(&self, kind: fmi2StatusKind) -> Result<(), Fmi2Error> {
        if kind > FMI2_TERMINATED {
            return Err(Fmi2Error::UnknownStatusKind(kind));
        }
        Err(Fmi2Error::StatusNotAvailable {
            kind,
            why: "is not available (fmi2DoStep never returns fmi2Pending)",
        })
    }
}

/// Why a function of an undeclared capability cannot be used.
pub fn unsupported(function: Function) -> Fmi2Error {
    Fmi2Error::Unsupported(match function {
        Function::CancelStep => {
            "no step is in progress: fmi2DoStep is synchronous and never returns fmi2Pending"
        }
        Function::GetDirectionalDerivative => {
            "directional derivatives are not provided (providesDirectionalDerivative=false)"
        }
        Function::SetRealInputDerivatives => {
            "input derivatives cannot be used (canInterpolateInputs=false)"
        }
        Function::GetRealOutputDerivatives => {
            "output derivatives are not provided (maxOutputDerivativeOrder=0)"
        }
        _ => "not supported",
    })
}

#[inline]
fn check_real(v: &'static VariableInfo, x: f64) -> Result<(), Fmi2Error> {
    if !x.is_finite() {
        return Err(Fmi2Error::NotFinite {
            name: v.name,
            value: x,
        });
    }
    if let Some(min) = v.min
        && x < min
    {
        return Err(Fmi2Error::BelowMinimum {
            name: v.name,
            value: x,
            min,
        });
    }
    if let Some(max) = v.max
        && x > max
    {
        return Err(Fmi2Error::AboveMaximum {
            name: v.name,
            value: x,
            max,
        });
    }
    Ok(())
}

#[inline]
fn check_integer(v: &'static VariableInfo, x: i32) -> Result<(), Fmi2Error> {
    if !v.is_item(x) {
        return Err(Fmi2Error::NotAnItem {
            name: v.name,
            value: x,
            items: v.item_values(),
        });
    }
    let value = f64::from(x);
    if v.min.is_some_and(|m| value < m) || v.max.is_some_and(|m| value > m) {
        return Err(Fmi2Error::IntegerOutOfRange {
            name: v.name,
            value: x,
        });
    }
    Ok(())
}
