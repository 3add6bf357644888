//! One sample of the sweep: a closed-loop run through the [`Master`](crate::master::Master)
//! (or, for the sweep's floor, on the models in process), watched for divergence, and the
//! metrics of its response.

use anyhow::Result;
use heli_models::experiment::{self, Experiment, Flow, GridError, LoopUnits, Outcome, Record};
use heli_models::metrics::RunMetrics;

/// Where a run is stopped as diverged (defined with the scheme, in `heli_models::experiment`).
pub use heli_models::experiment::DIVERGENCE_BOUND;

/// How a sample's run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    /// Ran to t_stop with a bounded response.
    Completed,
    /// Stopped at time t: an angle left the bound or became non-finite.
    Diverged { t: f64 },
    /// An FMU's doStep failed at time t (a state became non-finite inside the step).
    StepFailed { t: f64 },
}

impl End {
    pub fn is_stable(self) -> bool {
        self == End::Completed
    }

    /// Time the run ended at (t_stop for a completed run).
    pub fn time(self, t_stop: f64) -> f64 {
        match self {
            End::Completed => t_stop,
            End::Diverged { t } | End::StepFailed { t } => t,
        }
    }
}

/// Run `exp` on `units` (the FMUs' [`Master`](crate::master::Master), or the models in
/// process), recording into `rec` (reused from run to run); metrics only for a completed
/// (stable) run.
pub fn run<U>(
    units: &mut U,
    exp: &Experiment,
    rec: &mut Record,
) -> Result<(End, Option<RunMetrics>)>
where
    U: LoopUnits,
    U::Error: From<GridError> + Into<anyhow::Error>,
{
    rec.clear();
    let outcome = experiment::run(units, exp, |s| {
        if !s.angles_bounded() {
            return Flow::Stop;
        }
        rec.push(s);
        Flow::Continue
    })
    .map_err(Into::into)?;
    let end = match outcome {
        Outcome::Completed => End::Completed,
        Outcome::Stopped { t } => End::Diverged { t },
        Outcome::StepFailed { t, .. } => End::StepFailed { t },
    };
    if !end.is_stable() {
        return Ok((end, None));
    }
    Ok((end, Some(RunMetrics::of(rec, exp.reference, exp.window()))))
}
