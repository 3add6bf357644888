//! `fmi_call_cost FMU KIND N`: N Model Exchange derivative evaluations (KIND = me) or N
//! Co-Simulation steps of 1 ms (KIND = cs) of `dist/<FMU>.fmu` (FMU = plant or controller),
//! as `heli_sweep::call_cost` defines them, after one warm-up call; for instruction counts
//! under callgrind, where the difference of two runs (N2 - N1 calls) cancels loading and
//! initialization (docs/performance.md):
//!
//! ```text
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/fmi_call_cost plant me 20000
//! ```
//!
//! N < 10,000 for `cs` (with the warm-up, at most one block of the benchmark, from t = 0).

use std::hint::black_box;

use anyhow::{Result, bail};
use heli_sweep::call_cost::{CsStep, MeEvaluation, controller_workload, plant_workload};
use heli_sweep::fmus::FmuPaths;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [fmu, kind, n] = args.as_slice() else {
        bail!("usage: fmi_call_cost plant|controller me|cs N");
    };
    let n: usize = n.parse()?;
    let paths = FmuPaths::of_source_tree()?;
    let (path, w) = match fmu.as_str() {
        "plant" => (paths.plant, plant_workload()),
        "controller" => (paths.controller, controller_workload()),
        other => bail!("unknown FMU {other:?}: plant or controller"),
    };
    let mut sum = 0.0;
    match kind.as_str() {
        "me" => {
            let mut me = MeEvaluation::new(&path, &w)?;
            sum += me.evaluate();
            for _ in 0..n {
                sum += black_box(me.evaluate());
            }
        }
        "cs" => {
            if n >= 10_000 {
                bail!("cs: N < 10,000 (one block from t = 0)");
            }
            let mut cs = CsStep::new(&path, &w)?;
            sum += cs.step();
            for _ in 0..n {
                sum += black_box(cs.step());
            }
        }
        other => bail!("unknown kind {other:?}: me or cs"),
    }
    println!("{fmu} {kind} {n}: checksum {sum}");
    Ok(())
}
