//! The bodies of the exported C functions of FMI 2.0 Co-Simulation (`fmi2Functions.h`), generic
//! over the model; [`export_fmi2!`](crate::export_fmi2) turns them into the `extern "C"`
//! symbols of one model's shared library.
//!
//! Each function does only what needs raw pointers: it finds the instance behind the handle,
//! checks the calling state (once: the one place the calling sequence is enforced), checks and
//! converts every pointer argument, forwards to [`Instance`], and turns an error into a logged
//! message and its status (`Instance::fail`). No panic crosses the C boundary: a panic is
//! caught and reported as fmi2Fatal.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::{CStr, c_char};
use std::marker::PhantomData;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering, fence};
use std::sync::{LazyLock, PoisonError, RwLock};

use fmu_model::Model;

use crate::calling_state::{CallingState, Function, Interface};
use crate::error::{Fmi2Error, StateUse};
use crate::handles::{self, HandleMap};
use crate::instance::{self, Instance};
use crate::logger::Logger;
use crate::types::*;
use crate::user_memory;

/// The most values one call may pass. Far above any real use (a model has < 200 variables;
/// repeats are legal but pointless), and low enough that a garbage `nvr` is reported instead of
/// walking off the end of the importer's array.
pub const MAX_NVR: usize = 1 << 20;

/// The largest serialized state accepted: far above any model's (a few hundred bytes here),
/// low enough that a garbage size is reported instead of allocating it.
pub const MAX_SERIALIZED_SIZE: usize = 1 << 24;

type Live = RwLock<HandleMap<usize>>;

fn new_live() -> Live {
    RwLock::new(HandleMap::default())
}

/// The live instances of one model in this process. The `fmi2Component` an importer gets is a
/// token of this table (see `handles.rs`); the values are the addresses of the boxed
/// instances. This is the one piece of process-wide state of the layer: it holds no model data.
///
/// Every call looks its handle up here. The locked map is the authority; in front of it a
/// small cache answers the calls of a closed loop without the lock (whose two atomic
/// read-modify-writes per call were most of a lookup) and without thread-local storage (a
/// `__tls_get_addr` call per lookup in a shared library). Entries are filled only under the
/// map's read lock and removed under its write lock, before the instance is dropped, so the
/// cache never answers for a freed handle.
pub struct InstanceTable<M> {
    live: LazyLock<Live>,
    cache: [CacheSlot; CACHE_SLOTS],
    _model: PhantomData<fn() -> M>,
}

/// Slots of the lookup cache.
const CACHE_SLOTS: usize = 64;

/// The cache slot of `token`: successive tokens differ by `handles::STRIDE`, whose half is odd,
/// so 64 successive instances never share a slot (the conformance suite runs 16 of each model
/// on 8 threads).
#[inline]
fn slot_of(token: usize) -> usize {
    (token >> 1) % CACHE_SLOTS
}

/// One cached (token, address) pair behind a sequence lock: `sequence` is odd while a writer
/// changes the pair, and a reader takes the pair only if it read the same even sequence before
/// and after it. Every field is atomic, so a torn read is detected, never undefined.
struct CacheSlot {
    sequence: AtomicU64,
    token: AtomicUsize,
    address: AtomicUsize,
}

impl CacheSlot {
    const fn new() -> Self {
        CacheSlot {
            sequence: AtomicU64::new(0),
            token: AtomicUsize::new(EMPTY_TOKEN),
            address: AtomicUsize::new(0),
        }
    }

    /// The cached address of `token`, if this slot holds it.
    #[inline]
    fn read(&self, token: usize) -> Option<usize> {
        let before = self.sequence.load(Ordering::Acquire);
        let cached = self.token.load(Ordering::Relaxed);
        let address = self.address.load(Ordering::Relaxed);
        fence(Ordering::Acquire);
        let after = self.sequence.load(Ordering::Relaxed);
        (before.is_multiple_of(2) && before == after && cached == token && token != EMPTY_TOKEN)
            .then_some(address)
    }

    /// Stores the pair unless another writer holds the slot (then the cache just misses
    /// again). Callers hold the map's lock: the read lock to fill, the write lock to remove.
    fn write(&self, token: usize, address: usize) {
        let sequence = self.sequence.load(Ordering::Relaxed);
        if !sequence.is_multiple_of(2)
            || self
                .sequence
                .compare_exchange(sequence, sequence + 1, Ordering::Relaxed, Ordering::Relaxed)
                .is_err()
        {
            return;
        }
        // Orders the odd sequence before the new pair for a reader that sees the pair.
        fence(Ordering::Release);
        self.token.store(token, Ordering::Relaxed);
        self.address.store(address, Ordering::Relaxed);
        self.sequence.store(sequence + 2, Ordering::Release);
    }
}

/// The token of an empty slot. Tokens are odd (`handles.rs`), so no live instance has it; a
/// null handle, whose token it is, is refused by the check in `CacheSlot::read`.
const EMPTY_TOKEN: usize = 0;

impl<M: Model> InstanceTable<M> {
    pub const fn new() -> Self {
        InstanceTable {
            live: LazyLock::new(new_live),
            cache: [const { CacheSlot::new() }; CACHE_SLOTS],
            _model: PhantomData,
        }
    }

    #[inline]
    fn slot(&self, token: usize) -> &CacheSlot {
        &self.cache[slot_of(token)]
    }

    /// Keeps `instance` alive under a new handle.
    pub fn register(&self, instance: Box<Instance<M>>) -> fmi2Component {
        let address = Box::into_raw(instance) as usize;
        let token = self
            .live
            .write()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(address);
        handles::as_pointer(token)
    }

    /// The instance behind `c`, or None for anything that is not a live instance.
    ///
    /// SAFETY: the importer must not free an instance while another call on it is running (FMI
    /// 2.0, section 2.1.4: calls on one instance are not concurrent).
    #[inline]
    pub unsafe fn get<'a>(&self, c: fmi2Component) -> Option<&'a mut Instance<M>> {
        let token = handles::token_of(c);
        let address = match self.slot(token).read(token) {
            Some(address) => address,
            None => self.look_up_and_cache(token)?,
        };
        // SAFETY: registered addresses are live boxes until fmi2FreeInstance unregisters them.
        Some(unsafe { &mut *(address as *mut Instance<M>) })
    }

    /// The locked lookup of a token the cache did not hold. Out of line, so that the cache's
    /// test inlines into every exported function without this path's register pressure.
    #[cold]
    #[inline(never)]
    fn look_up_and_cache(&self, token: usize) -> Option<usize> {
        let live = self.live.read().unwrap_or_else(PoisonError::into_inner);
        let address = *live.get(token)?;
        // Under the read lock: a concurrent fmi2FreeInstance of this token cannot remove it
        // between the lookup and the fill.
        self.slot(token).write(token, address);
        Some(address)
    }

    /// Unregisters `c` and gives back its instance (None if it is not a live instance).
    pub fn take(&self, c: fmi2Component) -> Option<Box<Instance<M>>> {
        let token = handles::token_of(c);
        let mut live = self.live.write().unwrap_or_else(PoisonError::into_inner);
        let address = live.remove(token)?;
        // Under the write lock no reader fills a slot, so this write always takes it.
        let slot = self.slot(token);
        if slot.read(token).is_some() {
            slot.write(EMPTY_TOKEN, 0);
        }
        drop(live);
        // SAFETY: the address came from Box::into_raw in `register` and was registered until
        // just now, so this is its only owner.
        Some(unsafe { Box::from_raw(address as *mut Instance<M>) })
    }
}

impl<M: Model> Default for InstanceTable<M> {
    fn default() -> Self {
        Self::new()
    }
}

fn panic_message(payload: Box<dyn std::any::Any + Send>) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `body` on the instance behind `c` with panics caught. `checked`: the calling state is
/// checked first (everything but the functions of undeclared capabilities, whose answer is the
/// same in every state). A body's error is logged and becomes the returned status.
pub unsafe fn with_instance<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    function: Function,
    checked: bool,
    body: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, Fmi2Error>,
) -> fmi2Status {
    unsafe {
        with_instance_checked(
            table,
            c,
            || function.name(),
            |inst| {
                // The error is only built when the check fails (this runs on every call).
                if checked && !inst.may_call(function) {
                    Err(inst.illegal_call(function))
                } else {
                    Ok(())
                }
            },
            body,
        )
    }
}

/// [`with_instance`] with the calling-state check given as a function (`check`), for a layer
/// whose calling sequence is not the one of FMI 2.0 (the FMI 3.0 layer reuses this). `name`
/// gives the function's name for messages (only asked for when there is one to write).
pub unsafe fn with_instance_checked<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    name: impl Fn() -> &'static str,
    check: impl FnOnce(&Instance<M>) -> Result<(), Fmi2Error>,
    body: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, Fmi2Error>,
) -> fmi2Status {
    let Some(instance) = (unsafe { table.get(c) }) else {
        return FMI2_ERROR;
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        let result = match check(instance) {
            Ok(()) => body(instance),
            Err(e) => Err(e),
        };
        match result {
            Ok(status) => status,
            Err(e) => instance.fail_named(name(), &e),
        }
    }));
    result.unwrap_or_else(|payload| {
        let error = Fmi2Error::Internal(panic_message(payload));
        catch_unwind(AssertUnwindSafe(|| instance.fail_named(name(), &error))).unwrap_or(FMI2_FATAL)
    })
}

/// A slice from a C array of `n` elements.
#[inline]
pub unsafe fn c_slice<'a, T>(
    p: *const T,
    n: usize,
    name: &'static str,
) -> Result<&'a [T], Fmi2Error> {
    if n == 0 {
        return Ok(&[]);
    }
    if n > MAX_NVR {
        return Err(Fmi2Error::TooManyValues { n, max: MAX_NVR });
    }
    if p.is_null() {
        return Err(Fmi2Error::NullPointer(name));
    }
    if !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        return Err(Fmi2Error::Misaligned(name));
    }
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

#[inline]
pub unsafe fn c_slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    name: &'static str,
) -> Result<&'a mut [T], Fmi2Error> {
    unsafe { c_slice(p as *const T, n, name) }?;
    if n == 0 {
        return Ok(&mut []);
    }
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A UTF-8 string from a C string, or why it is not one.
pub unsafe fn c_str<'a>(p: fmi2String) -> Result<&'a str, &'static str> {
    if p.is_null() {
        return Err("is a null pointer");
    }
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| "is not valid UTF-8")
}

/// `*p`, read without trusting `p` (see `user_memory`, also for the safety contract).
unsafe fn read_in<T: Copy>(p: *const T, what: &'static str) -> Result<T, Fmi2Error> {
    unsafe { user_memory::read(p) }.map_err(|f| Fmi2Error::from_fault(f, what, false))
}

/// `*p = value`, written without trusting `p`.
pub unsafe fn write_out<T: Copy>(p: *mut T, value: T, what: &'static str) -> Result<(), Fmi2Error> {
    unsafe { user_memory::write(p, value) }.map_err(|f| Fmi2Error::from_fault(f, what, true))
}

/// What an `fmi2FMUstate*` argument holds, read without trusting the pointer.
enum StateSlot {
    /// The argument is a live state itself, passed by value as some importers do (fmusim)
    /// instead of a pointer to it. Recognisable because handles are odd and a pointer to the
    /// importer's variable is aligned.
    ByValue(fmi2FMUstate),
    /// The importer's variable holds null: a new state is wanted, or nothing is to be freed.
    Empty,
    /// The importer's variable holds this (not yet checked) handle.
    Holds(fmi2FMUstate),
}

/// Reads the `fmi2FMUstate*` argument `state` of `function`; a state passed by value is logged
/// as a warning (and then used as that state).
unsafe fn read_slot<M: Model>(
    inst: &Instance<M>,
    state: *mut fmi2FMUstate,
    function: Function,
) -> Result<StateSlot, Fmi2Error> {
    if inst.is_live_state(state.cast()) {
        inst.logger().warning(&format!(
            "{}: FMUstate is a live state passed by value (the standard passes a pointer to \
             it); used as that state",
            function.name()
        ));
        return Ok(StateSlot::ByValue(state.cast()));
    }
    let current = unsafe { read_in(state, "FMUstate") }?;
    Ok(if current.is_null() {
        StateSlot::Empty
    } else {
        StateSlot::Holds(current)
    })
}

/// Writes the handle of the just made state `new` to the importer's variable; if that cannot
/// be written, the state is freed again (nobody could ever free it).
unsafe fn hand_out<M: Model>(
    inst: &mut Instance<M>,
    state: *mut fmi2FMUstate,
    new: fmi2FMUstate,
) -> Result<(), Fmi2Error> {
    if let Err(e) = unsafe { write_out(state, new, "FMUstate") } {
        inst.free_state(new)?;
        return Err(e);
    }
    Ok(())
}

/// An instance's getter (`Instance::get_real`, ...): value references in, values out.
pub type Getter<M, T> = fn(&mut Instance<M>, &[u32], &mut [T]) -> Result<(), Fmi2Error>;
/// An instance's setter (`Instance::set_real`, ...).
pub type Setter<M, T> = fn(&mut Instance<M>, &[u32], &[T]) -> Result<(), Fmi2Error>;

pub fn ok(_: ()) -> fmi2Status {
    FMI2_OK
}

// ----------------------------------------------------------------------------------------------
// Functions without an instance
// ----------------------------------------------------------------------------------------------

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe fn instantiate<M: Model>(
    table: &InstanceTable<M>,
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    catch_unwind(AssertUnwindSafe(|| unsafe {
        try_instantiate(table, instance_name, fmu_type, guid, functions, logging_on)
    }))
    .unwrap_or(std::ptr::null_mut())
}

unsafe fn try_instantiate<M: Model>(
    table: &InstanceTable<M>,
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    // Without the callback structure there is no way to report anything.
    let Ok(callbacks) = (unsafe { c_slice(functions, 1, "functions") }) else {
        return std::ptr::null_mut();
    };
    let callbacks = callbacks[0];
    let info = M::info();
    let name = unsafe { c_str(instance_name) };
    let logger = Logger::new(
        callbacks.logger,
        callbacks.componentEnvironment,
        name.unwrap_or("?"),
        logging_on != FMI2_FALSE,
        info.log_categories,
    );
    let fail = |msg: String| {
        logger.error(&format!("fmi2Instantiate: {msg}"));
        std::ptr::null_mut()
    };
    if let Err(why) = name {
        return fail(format!("instanceName {why}"));
    }
    let interface = match fmu_type {
        FMI2_CO_SIMULATION => Interface::CoSimulation,
        FMI2_MODEL_EXCHANGE if info.model_exchange => Interface::ModelExchange,
        _ if info.model_exchange => {
            return fail(format!(
                "fmuType = {fmu_type} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
            ));
        }
        _ => {
            return fail(format!(
                "fmuType = {fmu_type}: this FMU implements Co-Simulation (fmi2CoSimulation = 1) only"
            ));
        }
    };
    let guid = match unsafe { c_str(guid) } {
        Ok(g) => g,
        Err(why) => return fail(format!("fmuGUID {why}")),
    };
    if guid != info.guid {
        return fail(format!(
            "fmuGUID {guid} does not match this binary ({} has GUID {})",
            info.model_identifier, info.guid
        ));
    }
    table.register(Box::new(Instance::new(logger, interface)))
}

pub unsafe fn free_instance<M: Model>(table: &InstanceTable<M>, c: fmi2Component) {
    // Unregistered first, so a second free of the same token is recognised and ignored.
    let Some(instance) = table.take(c) else {
        return;
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        instance.logger().event("instance freed");
        drop(instance);
    }));
}

// ----------------------------------------------------------------------------------------------
// Common functions
// ----------------------------------------------------------------------------------------------

pub unsafe fn set_debug_logging<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, Function::SetDebugLogging, true, |inst| {
            let list = c_slice(categories, n_categories, "categories[]")?;
            let mut names = Vec::with_capacity(list.len());
            for (i, &p) in list.iter().enumerate() {
                names.push(c_str(p).map_err(|why| Fmi2Error::BadString {
                    what: format!("categories[{i}]"),
                    why,
                })?);
            }
            // An error is logged even when this call switched logging off: the instance's
            // settings change only when the call succeeds.
            inst.set_debug_logging(logging_on != FMI2_FALSE, &names)
                .map(ok)
        })
    }
}

pub unsafe fn setup_experiment<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, Function::SetupExperiment, true, |inst| {
            inst.logger().call(|| {
                format!(
                    "fmi2SetupExperiment(tolerance={tolerance}, start={start_time}, stop={stop_time})"
                )
            });
            inst.setup_experiment(
                (tolerance_defined != FMI2_FALSE).then_some(tolerance),
                start_time,
                (stop_time_defined != FMI2_FALSE).then_some(stop_time),
            )
            .map(ok)
        })
    }
}

pub unsafe fn enter_initialization_mode<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
) -> fmi2Status {
    let f = Function::EnterInitializationMode;
    unsafe {
        with_instance(table, c, f, true, |inst| {
            inst.logger().call(|| format!("{}()", f.name()));
            inst.enter_initialization_mode().map(ok)
        })
    }
}

pub unsafe fn exit_initialization_mode<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
) -> fmi2Status {
    let f = Function::ExitInitializationMode;
    unsafe {
        with_instance(table, c, f, true, |inst| {
            inst.logger().call(|| format!("{}()", f.name()));
            inst.exit_initialization_mode()
        })
    }
}

pub unsafe fn terminate<M: Model>(table: &InstanceTable<M>, c: fmi2Component) -> fmi2Status {
    let f = Function::Terminate;
    unsafe {
        with_instance(table, c, f, true, |inst| {
            inst.logger().call(|| format!("{}()", f.name()));
            inst.terminate().map(ok)
        })
    }
}

pub unsafe fn reset<M: Model>(table: &InstanceTable<M>, c: fmi2Component) -> fmi2Status {
    let f = Function::Reset;
    unsafe {
        with_instance(table, c, f, true, |inst| {
            inst.logger().call(|| format!("{}()", f.name()));
            inst.reset().map(ok)
        })
    }
}

/// fmi2GetReal, fmi2GetInteger, fmi2GetBoolean: the arrays checked, then `get` on the instance.
pub unsafe fn get_values<M: Model, T: std::fmt::Debug>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    function: Function,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    get: Getter<M, T>,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, function, true, |inst| {
            let vrs = c_slice(vr, nvr, "vr[]")?;
            let out = c_slice_mut(value, nvr, "value[]")?;
            inst.logger()
                .call(|| format!("{}(vr={vrs:?})", function.name()));
            get(inst, vrs, out).map(ok)
        })
    }
}

/// fmi2SetReal, fmi2SetInteger, fmi2SetBoolean: the arrays checked, then `set` on the instance.
pub unsafe fn set_values<M: Model, T: std::fmt::Debug>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    function: Function,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    set: Setter<M, T>,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, function, true, |inst| {
            let vrs = c_slice(vr, nvr, "vr[]")?;
            let values = c_slice(value, nvr, "value[]")?;
            inst.logger()
                .call(|| format!("{}(vr={vrs:?}, value={values:?})", function.name()));
            set(inst, vrs, values).map(ok)
        })
    }
}

/// fmi2GetString and fmi2SetString: no model has String variables.
pub unsafe fn string_values<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    function: Function,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, function, true, |inst| {
            let vrs = c_slice(vr, nvr, "vr[]")?;
            c_slice(value, nvr, "value[]")?;
            inst.string_access(vrs).map(ok)
        })
    }
}

// ----------------------------------------------------------------------------------------------
// FMU state
// ----------------------------------------------------------------------------------------------

/// fmi2GetFMUstate: `state` points to null (a new state is made and its handle written back) or
/// to a live state (overwritten). A live state passed by value in place of the pointer is
/// overwritten too, with a warning.
pub unsafe fn get_fmu_state<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = Function::GetFMUstate;
    unsafe {
        with_instance(table, c, f, true, |inst| match read_slot(inst, state, f)? {
            StateSlot::ByValue(s) | StateSlot::Holds(s) => inst.overwrite_state(s).map(ok),
            StateSlot::Empty => {
                let new = inst.new_state();
                hand_out(inst, state, new).map(ok)
            }
        })
    }
}

pub unsafe fn set_fmu_state<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    state: fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, Function::SetFMUstate, true, |inst| {
            inst.set_fmu_state(state).map(ok)
        })
    }
}

/// fmi2FreeFMUstate: `state` points to a live state (freed, and null written back) or to null
/// (nothing to do). A live state passed by value in place of the pointer is freed, with a
/// warning (fmusim calls it that way).
pub unsafe fn free_fmu_state<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = Function::FreeFMUstate;
    unsafe {
        with_instance(table, c, f, true, |inst| match read_slot(inst, state, f)? {
            StateSlot::ByValue(s) => inst.free_state(s).map(ok),
            // The standard: freeing a null state is a no-op.
            StateSlot::Empty => Ok(FMI2_OK),
            StateSlot::Holds(s) => {
                if !inst.is_live_state(s) {
                    return Err(Fmi2Error::UnknownFmuState(StateUse::Free));
                }
                // Null written back first: if the importer's variable cannot be written, the
                // state stays live (and freeable), instead of leaving a dangling handle behind.
                write_out(state, std::ptr::null_mut(), "FMUstate")?;
                inst.free_state(s).map(ok)
            }
        })
    }
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, Function::SerializedFMUstateSize, true, |inst| {
            let n = inst.serialized_size(state)?;
            write_out(size, n, "size").map(ok)
        })
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    state: fmi2FMUstate,
    serialized: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, Function::SerializeFMUstate, true, |inst| {
            if size == 0 || serialized.is_null() {
                return Err(Fmi2Error::NoBuffer);
            }
            let bytes = inst.serialize(state, size)?;
            user_memory::write_bytes(serialized.cast(), &bytes)
                .map_err(|f| Fmi2Error::from_fault(f, "serializedState", true))
                .map(ok)
        })
    }
}

/// fmi2DeSerializeFMUstate: like fmi2GetFMUstate, with the state read from the buffer.
pub unsafe fn deserialize_fmu_state<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    serialized: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = Function::DeSerializeFMUstate;
    unsafe {
        with_instance(table, c, f, true, |inst| {
            if size == 0 || serialized.is_null() {
                return Err(Fmi2Error::NoBuffer);
            }
            if size > MAX_SERIALIZED_SIZE {
                return Err(Fmi2Error::TooManyValues {
                    n: size,
                    max: MAX_SERIALIZED_SIZE,
                });
            }
            let buffer = user_memory::read_bytes(serialized.cast(), size)
                .map_err(|f| Fmi2Error::from_fault(f, "serializedState", false))?;
            match read_slot(inst, state, f)? {
                StateSlot::ByValue(s) | StateSlot::Holds(s) => {
                    inst.deserialize(&buffer, Some(s)).map(|_| FMI2_OK)
                }
                StateSlot::Empty => {
                    let new = inst.deserialize(&buffer, None)?;
                    hand_out(inst, state, new).map(ok)
                }
            }
        })
    }
}

// ----------------------------------------------------------------------------------------------
// Capabilities the model descriptions do not declare
// ----------------------------------------------------------------------------------------------

/// fmi2GetDirectionalDerivative, fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives,
/// fmi2CancelStep: refused with the reason in every state but Fatal (where nothing but
/// fmi2FreeInstance is allowed).
pub unsafe fn unsupported<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    function: Function,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, function, false, |inst| {
            Err(match inst.check_state(function) {
                Err(
                    e @ (Fmi2Error::IllegalCall(CallingState::Fatal)
                    | Fmi2Error::WrongInterface { .. }),
                ) => e,
                _ => instance::unsupported(function),
            })
        })
    }
}

// ----------------------------------------------------------------------------------------------
// Co-Simulation
// ----------------------------------------------------------------------------------------------

pub unsafe fn do_step<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, Function::DoStep, true, |inst| {
            inst.logger().call(|| {
                format!("fmi2DoStep(t={current_communication_point}, h={communication_step_size})")
            });
            inst.do_step(current_communication_point, communication_step_size)
                .map(ok)
        })
    }
}

/// fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus: never available.
pub unsafe fn get_other_status<M: Model, T>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    function: Function,
    kind: fmi2StatusKind,
    value: *mut T,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, function, true, |inst| {
            if value.is_null() {
                return Err(Fmi2Error::NullPointer("value"));
            }
            inst.get_other_status(kind).map(ok)
        })
    }
}

pub unsafe fn get_real_status<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, Function::GetRealStatus, true, |inst| {
            let status = inst.get_real_status(kind)?;
            write_out(value, status, "value").map(ok)
        })
    }
}

pub unsafe fn get_boolean_status<M: Model>(
    table: &InstanceTable<M>,
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance(table, c, Function::GetBooleanStatus, true, |inst| {
            let status = inst.get_boolean_status(kind)?;
            write_out(value, status, "value").map(ok)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cache_slot_answers_only_for_its_token() {
        let slot = CacheSlot::new();
        // An empty slot does not answer for the null handle, whose token is the empty one.
        assert_eq!(slot.read(EMPTY_TOKEN), None);
        assert_eq!(slot.read(7), None);
        slot.write(7, 0x1000);
        assert_eq!(slot.read(7), Some(0x1000));
        assert_eq!(slot.read(9), None);
        slot.write(EMPTY_TOKEN, 0);
        assert_eq!(slot.read(7), None);
        assert_eq!(slot.read(EMPTY_TOKEN), None);
    }

    #[test]
    fn a_slot_being_written_neither_answers_nor_takes_a_second_writer() {
        let slot = CacheSlot::new();
        slot.write(7, 0x1000);
        // A writer holds the slot (odd sequence): readers miss, a second writer leaves it.
        slot.sequence.fetch_add(1, Ordering::Relaxed);
        assert_eq!(slot.read(7), None);
        slot.write(9, 0x2000);
        slot.sequence.fetch_add(1, Ordering::Relaxed);
        assert_eq!(slot.read(7), Some(0x1000));
        assert_eq!(slot.read(9), None);
    }

    #[test]
    fn successive_tokens_take_distinct_slots() {
        let mut map = HandleMap::default();
        let slots: std::collections::HashSet<usize> =
            (0..CACHE_SLOTS).map(|_| slot_of(map.insert(()))).collect();
        assert_eq!(slots.len(), CACHE_SLOTS);
    }
}
