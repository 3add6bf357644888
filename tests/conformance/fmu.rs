//! The FMUs under test, loaded the way an importer loads them: `dist/<id>.fmu` is unzipped, its
//! `modelDescription.xml` read, and its shared library opened through the raw
//! `Fmi2Binding` (function pointers, no safety layer), so that any argument can be passed.
//!
//! Every `modelDescription/<id>.xml` of the repository names one FMU; a missing or stale
//! `dist/<id>.fmu` is a failure with the command that fixes it, never a silent skip.

use std::ffi::{CString, c_char, c_void};
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use fmi::fmi2::binding as b;
use fmi::fmi2::import::Fmi2Import;
use fmi::traits::FmiImport;

use super::description::{self, Description};
use super::log_sink::{self, LogSink};

pub use b::{fmi2Component, fmi2FMUstate, fmi2Status};

pub const OK: fmi2Status = b::fmi2Status_fmi2OK;
pub const WARNING: fmi2Status = b::fmi2Status_fmi2Warning;
pub const DISCARD: fmi2Status = b::fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = b::fmi2Status_fmi2Error;
pub const CO_SIMULATION: b::fmi2Type = b::fmi2Type_fmi2CoSimulation;
pub const MODEL_EXCHANGE: b::fmi2Type = b::fmi2Type_fmi2ModelExchange;

pub struct Fmu {
    pub description: Description,
    pub lib: b::Fmi2Binding,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load(xml_path: &Path) -> Fmu {
    let id = xml_path
        .file_stem()
        .and_then(|s| s.to_str())
        .expect("model description file name");
    let fmu_path = root().join("dist").join(format!("{id}.fmu"));
    assert!(
        fmu_path.exists(),
        "{} is missing: run `cargo xtask dist` first (or `cargo xtask test`)",
        fmu_path.display()
    );
    let import: Fmi2Import = fmi::import::from_path(&fmu_path)
        .unwrap_or_else(|e| panic!("cannot unzip {}: {e}", fmu_path.display()));
    let packaged = std::fs::read_to_string(import.archive_path().join("modelDescription.xml"))
        .expect("modelDescription.xml in the FMU");
    let source = std::fs::read_to_string(xml_path).expect("model description source");
    assert_eq!(
        packaged,
        source,
        "{} is stale (its modelDescription.xml differs from {}): run `cargo xtask dist`",
        fmu_path.display(),
        xml_path.display()
    );
    let description = description::parse(&packaged)
        .unwrap_or_else(|e| panic!("{}: cannot read the model description: {e}", id));
    assert_eq!(description.model_identifier, id);
    let lib = import
        .binding(&description.model_identifier)
        .unwrap_or_else(|e| panic!("cannot load the library of {id}: {e}"));
    // The import (and its temporary directory) is dropped here; the library stays mapped.
    Fmu { description, lib }
}

/// Every FMU of the repository, loaded once per test process.
pub fn all() -> &'static [Fmu] {
    static FMUS: OnceLock<Vec<Fmu>> = OnceLock::new();
    FMUS.get_or_init(|| {
        let mut xmls: Vec<PathBuf> = std::fs::read_dir(root().join("modelDescription"))
            .expect("modelDescription/")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "xml"))
            .collect();
        xmls.sort();
        assert!(!xmls.is_empty(), "no model descriptions");
        xmls.iter().map(|p| load(p)).collect()
    })
}

impl Fmu {
    pub fn id(&self) -> &str {
        &self.description.model_identifier
    }

    pub fn guid(&self) -> CString {
        CString::new(self.description.guid.clone()).expect("GUID without NUL")
    }

    /// A new instance with logging on and every category enabled.
    pub fn instance(&self, name: &str) -> Instance<'_> {
        self.try_instance(name, true)
            .unwrap_or_else(|| panic!("{}: fmi2Instantiate failed", self.id()))
    }

    pub fn try_instance(&self, name: &str, logging_on: bool) -> Option<Instance<'_>> {
        self.try_instance_of(name, logging_on, CO_SIMULATION)
    }

    /// A new instance of either interface (`fmu_type`), or None if fmi2Instantiate refused.
    pub fn try_instance_of(
        &self,
        name: &str,
        logging_on: bool,
        fmu_type: b::fmi2Type,
    ) -> Option<Instance<'_>> {
        let sink = Arc::new(LogSink::default());
        let callbacks = Box::new(callbacks(&sink));
        let cname = CString::new(name).expect("instance name without NUL");
        let c = unsafe {
            self.lib.fmi2Instantiate(
                cname.as_ptr(),
                fmu_type,
                self.guid().as_ptr(),
                c"file:///nonexistent/resources".as_ptr(),
                &*callbacks,
                0,
                i32::from(logging_on),
            )
        };
        if c.is_null() {
            return None;
        }
        Some(Instance {
            fmu: self,
            c,
            name: name.to_string(),
            sink,
            _callbacks: callbacks,
        })
    }
}

unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    unsafe { libc::calloc(n, size) }
}

unsafe extern "C" fn free(p: *mut c_void) {
    unsafe { libc::free(p) }
}

/// A complete callback structure that logs into `sink`.
pub fn callbacks(sink: &LogSink) -> b::fmi2CallbackFunctions {
    b::fmi2CallbackFunctions {
        logger: log_sink::callback(),
        allocateMemory: Some(allocate),
        freeMemory: Some(free),
        stepFinished: None,
        componentEnvironment: sink.environment(),
    }
}

/// One live instance; freed on drop.
pub struct Instance<'a> {
    pub fmu: &'a Fmu,
    pub c: fmi2Component,
    pub name: String,
    pub sink: Arc<LogSink>,
    /// Kept alive for the instance's lifetime: an FMU may keep the pointer.
    _callbacks: Box<b::fmi2CallbackFunctions>,
}

// SAFETY: an instance may be used from any thread as long as calls to it are not concurrent
// (FMI 2.0, section 2.1.4); the wrapper is moved, never shared.
unsafe impl Send for Instance<'_> {}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        unsafe { self.fmu.lib.fmi2FreeInstance(self.c) };
    }
}

impl Instance<'_> {
    pub fn lib(&self) -> &b::Fmi2Binding {
        &self.fmu.lib
    }

    pub fn d(&self) -> &Description {
        &self.fmu.description
    }

    /// Free now (for tests of fmi2FreeInstance itself); the drop then does nothing.
    pub fn free(mut self) {
        unsafe { self.fmu.lib.fmi2FreeInstance(self.c) };
        self.c = std::ptr::null_mut();
    }

    pub fn setup(&self) -> fmi2Status {
        let d = self.d();
        unsafe {
            self.lib()
                .fmi2SetupExperiment(self.c, 0, 0.0, d.start_time, 0, 0.0)
        }
    }

    pub fn enter_init(&self) -> fmi2Status {
        unsafe { self.lib().fmi2EnterInitializationMode(self.c) }
    }

    pub fn exit_init(&self) -> fmi2Status {
        unsafe { self.lib().fmi2ExitInitializationMode(self.c) }
    }

    /// Instantiated -> StepComplete, asserting every call succeeds.
    pub fn initialize(&self) {
        assert_eq!(self.setup(), OK, "{}: fmi2SetupExperiment", self.fmu.id());
        assert_eq!(self.enter_init(), OK, "{}: fmi2EnterInit", self.fmu.id());
        let s = self.exit_init();
        assert!(
            s == OK || s == WARNING,
            "{}: fmi2ExitInit = {s}",
            self.fmu.id()
        );
    }

    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { self.lib().fmi2DoStep(self.c, t, h, 1) }
    }

    pub fn terminate(&self) -> fmi2Status {
        unsafe { self.lib().fmi2Terminate(self.c) }
    }

    pub fn reset(&self) -> fmi2Status {
        unsafe { self.lib().fmi2Reset(self.c) }
    }

    pub fn get_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe {
            self.lib()
                .fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        (s, out)
    }

    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe {
            self.lib()
                .fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        }
    }

    pub fn get_integer(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![i32::MIN; vrs.len()];
        let s = unsafe {
            self.lib()
                .fmi2GetInteger(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        (s, out)
    }

    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        unsafe {
            self.lib()
                .fmi2SetInteger(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        }
    }

    pub fn get_boolean(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![-7; vrs.len()];
        let s = unsafe {
            self.lib()
                .fmi2GetBoolean(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        (s, out)
    }

    pub fn set_boolean(&self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        unsafe {
            self.lib()
                .fmi2SetBoolean(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        }
    }

    pub fn get_state(&self) -> (fmi2Status, fmi2FMUstate) {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let status = unsafe { self.lib().fmi2GetFMUstate(self.c, &mut s) };
        (status, s)
    }

    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        unsafe { self.lib().fmi2SetFMUstate(self.c, s) }
    }

    pub fn free_state(&self, s: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { self.lib().fmi2FreeFMUstate(self.c, s) }
    }

    /// Serialize `s`, asserting success.
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        let status = unsafe { self.lib().fmi2SerializedFMUstateSize(self.c, s, &mut size) };
        assert_eq!(status, OK, "{}: fmi2SerializedFMUstateSize", self.fmu.id());
        let mut bytes = vec![0u8; size];
        let status = unsafe {
            self.lib()
                .fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr() as *mut c_char, size)
        };
        assert_eq!(status, OK, "{}: fmi2SerializeFMUstate", self.fmu.id());
        bytes
    }

    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let status = unsafe {
            self.lib().fmi2DeSerializeFMUstate(
                self.c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut s,
            )
        };
        (status, s)
    }

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).expect("category"))
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        unsafe {
            self.lib()
                .fmi2SetDebugLogging(self.c, i32::from(on), ptrs.len(), ptrs.as_ptr())
        }
    }

    /// Switch every category off, then only `logStatusError` on: each error path must then
    /// produce exactly one message.
    pub fn errors_only(&self) {
        assert_eq!(self.set_debug_logging(false, &[]), OK);
        assert_eq!(self.set_debug_logging(true, &["logStatusError"]), OK);
        self.sink.take();
    }
}
