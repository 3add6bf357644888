//! The Rust co-simulation master of heli_plant.fmu + heli_controller.fmu (through the `fmi`
//! crate's importer, running the project's one Gauss-Seidel scheme) and a Monte Carlo
//! robustness sweep over the plant's physical parameters, with its summary and CSV files.

pub mod call_cost;
pub mod closed_loop;
pub mod fmus;
pub mod master;
pub mod output;
pub mod robust_check;
pub mod sampling;
pub mod stats;
pub mod summary;
pub mod sweep;
