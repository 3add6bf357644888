//! Conformance and fault-injection suite for every FMU of the repository (issue 5).
//!
//! Each `dist/<id>.fmu` (one per `modelDescription/<id>.xml`; build them with `cargo xtask dist`)
//! is unzipped and its shared library loaded through the raw `Fmi2Binding`, so that the tests can
//! pass any argument, however wrong. Expectations come from the FMI 2.0 standard
//! (`standard.rs`) and from the model descriptions (`description.rs`), never from the FMU's code.
//!
//! - `calling_sequence`: every function in every reachable state against the standard's table.
//! - `hostile`: null pointers, absurd sizes, unknown and mistyped value references, NaN, bad
//!   instantiation arguments.
//! - `fmu_state`: randomized mutation and truncation of serialized states, foreign and freed
//!   states.
//! - `state_pointers`: every kind of `fmi2FMUstate*` argument, and fmusim's save/restore calls.
//! - `threads`: many instances stepped concurrently reproduce the sequential trajectories.
//! - `logging`: the logger contract (one readable message per error, silence when off).
//! - `model_exchange`: the Model Exchange state machine (section 3.2.3, every function in every
//!   state), the state vector's arguments, event indicators, FMU states in Model Exchange.
//! - `jacobian`: directional derivatives against central differences, and the declared
//!   `ModelStructure` dependencies against the partial derivatives that are non-zero.

mod calling_sequence;
mod checks;
mod description;
mod fmu;
mod fmu_state;
mod forge;
mod hostile;
mod jacobian;
mod log_sink;
mod logging;
mod model_exchange;
mod standard;
mod state_pointers;
mod threads;
