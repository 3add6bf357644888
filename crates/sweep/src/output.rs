//! CSV files: one row per (sample, controller) of a sweep, and one row per communication
//! point of a single run. Numbers are written in Rust's shortest round-trip form, so a reader
//! gets back the exact f64; "inf" = not settled (or never reached 90 %), "nan" = no value
//! (the run was unstable, or the metric does not exist in this case).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use heli_models::cases;
use heli_models::experiment::Sample;
use heli_models::metrics::{AxisMetrics, RunMetrics};
use heli_models::params::{HeliParams, UNCERTAIN};

use crate::closed_loop::End;
use crate::sweep::SampleResult;

const AXIS_COLUMNS: [&str; 7] = [
    "rise_time",
    "settling_time",
    "overshoot",
    "ise",
    "iae",
    "window_ise",
    "window_max_error",
];

fn create(path: &Path) -> Result<BufWriter<File>> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    Ok(BufWriter::new(
        File::create(path).with_context(|| format!("creating {}", path.display()))?,
    ))
}

fn axis_values(m: Option<&AxisMetrics>) -> [f64; 7] {
    match m {
        None => [f64::NAN; 7],
        Some(a) => [
            a.rise_time.unwrap_or(f64::NAN),
            a.settling_time.unwrap_or(f64::INFINITY),
            a.overshoot_percent,
            a.ise,
            a.iae,
            a.window_ise.unwrap_or(f64::NAN),
            a.window_max_error.unwrap_or(f64::NAN),
        ],
    }
}

/// The column names of [`SamplesWriter`].
pub fn sample_columns() -> Vec<String> {
    let mut cols: Vec<String> = vec!["sample".into(), "controller".into()];
    cols.extend(HeliParams::NAMES[..UNCERTAIN].iter().map(|p| p.to_string()));
    cols.extend(["stable".into(), "end_time".into()]);
    for axis in ["pitch", "yaw"] {
        cols.extend(AXIS_COLUMNS.iter().map(|c| format!("{axis}_{c}")));
    }
    cols.extend(["peak_V_p".into(), "peak_V_y".into()]);
    cols
}

/// Writes samples.csv row by row, as a sweep's results come in (see `sweep::run_streaming`).
pub struct SamplesWriter {
    w: BufWriter<File>,
    t_stop: f64,
}

impl SamplesWriter {
    /// Creates `path` with its header; `t_stop` is the end time of a completed run.
    pub fn create(path: &Path, t_stop: f64) -> Result<SamplesWriter> {
        let mut w = create(path)?;
        writeln!(w, "{}", sample_columns().join(","))?;
        Ok(SamplesWriter { w, t_stop })
    }

    /// One result's row.
    pub fn row(&mut self, r: &SampleResult) -> Result<()> {
        write!(self.w, "{},{}", r.index, r.controller.name)?;
        for p in &r.parameters {
            write!(self.w, ",{p}")?;
        }
        write!(
            self.w,
            ",{},{}",
            u8::from(r.end.is_stable()),
            r.end.time(self.t_stop)
        )?;
        let m = r.metrics.as_ref();
        for axis in [m.map(|m| &m.pitch), m.map(|m| &m.yaw)] {
            for v in axis_values(axis) {
                write!(self.w, ",{v}")?;
            }
        }
        let peak = m.map_or([f64::NAN; 2], |m| m.peak_v);
        writeln!(self.w, ",{},{}", peak[0], peak[1])?;
        Ok(())
    }

    pub fn finish(mut self) -> Result<()> {
        self.w.flush()?;
        Ok(())
    }
}

/// Every result of a sweep, one row each.
pub fn write_samples(path: &Path, results: &[SampleResult], t_stop: f64) -> Result<()> {
    let mut w = SamplesWriter::create(path, t_stop)?;
    for r in results {
        w.row(r)?;
    }
    w.finish()
}

/// The metrics of one axis from the seven values [`axis_values`] writes.
fn axis_metrics(v: &[f64]) -> AxisMetrics {
    let finite = |x: f64| (!x.is_nan()).then_some(x);
    AxisMetrics {
        rise_time: finite(v[0]),
        settling_time: (v[1] != f64::INFINITY).then_some(v[1]),
        overshoot_percent: v[2],
        ise: v[3],
        iae: v[4],
        window_ise: finite(v[5]),
        window_max_error: finite(v[6]),
    }
}

/// The results of a file written by [`write_samples`], in its row order: the inverse of
/// [`write_samples`] (numbers are shortest round-trip text, so every f64 comes back exactly;
/// writing the results again gives the same bytes). The file does not tell a run that left the
/// divergence bound from one whose doStep failed: both come back as [`End::Diverged`] at their
/// end time, which is all the CSV and the summary use of them.
pub fn read_samples(path: &Path) -> Result<Vec<SampleResult>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let columns = sample_columns().join(",");
    if lines.next() != Some(columns.as_str()) {
        bail!(
            "{}: the first line is not the header of a sweep's samples.csv ({columns})",
            path.display()
        );
    }
    let width = sample_columns().len();
    let mut results = Vec::new();
    for (n, line) in lines.enumerate() {
        let row = n + 2;
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != width {
            bail!(
                "{}: row {row} has {} fields, not {width}",
                path.display(),
                fields.len()
            );
        }
        let index = fields[0]
            .parse::<u64>()
            .with_context(|| format!("{}: row {row}: sample {:?}", path.display(), fields[0]))?;
        let controller = cases::experiments()
            .controller(fields[1])
            .map_err(|e| anyhow!("{}: row {row}: {e}", path.display()))?;
        let numbers: Vec<f64> = fields[2..]
            .iter()
            .map(|f| f.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .with_context(|| format!("{}: row {row} is not numbers", path.display()))?;
        let parameters: [f64; UNCERTAIN] = std::array::from_fn(|i| numbers[i]);
        let (stable, end_time) = (numbers[UNCERTAIN], numbers[UNCERTAIN + 1]);
        let m = &numbers[UNCERTAIN + 2..];
        let (end, metrics) = if stable == 1.0 {
            let metrics = RunMetrics {
                pitch: axis_metrics(&m[..7]),
                yaw: axis_metrics(&m[7..14]),
                peak_v: [m[14], m[15]],
            };
            (End::Completed, Some(metrics))
        } else if stable == 0.0 {
            (End::Diverged { t: end_time }, None)
        } else {
            bail!(
                "{}: row {row}: stable is {stable}, not 0 or 1",
                path.display()
            );
        };
        results.push(SampleResult {
            index,
            controller,
            parameters,
            end,
            metrics,
        });
    }
    Ok(results)
}

/// The column names of [`TrajectoryWriter`], qualified as the fmpy driver records them.
pub const TRAJECTORY_COLUMNS: [&str; 13] = [
    "time",
    "plant.pitch",
    "plant.yaw",
    "plant.pitch_rate",
    "plant.yaw_rate",
    "controller.V_p",
    "controller.V_y",
    "controller.u_p",
    "controller.u_y",
    "controller.pitch_ref",
    "controller.yaw_ref",
    "plant.d_p",
    "plant.d_y",
];

/// Writes one run, one row per communication point.
pub struct TrajectoryWriter {
    w: BufWriter<File>,
}

impl TrajectoryWriter {
    pub fn create(path: &Path) -> Result<TrajectoryWriter> {
        let mut w = create(path)?;
        writeln!(w, "{}", TRAJECTORY_COLUMNS.join(","))?;
        Ok(TrajectoryWriter { w })
    }

    pub fn row(&mut self, s: &Sample) -> std::io::Result<()> {
        let values = [
            s.t, s.y[0], s.y[1], s.y[2], s.y[3], s.v[0], s.v[1], s.u[0], s.u[1], s.r[0], s.r[1],
            s.d[0], s.d[1],
        ];
        let text: Vec<String> = values.iter().map(|v| v.to_string()).collect();
        writeln!(self.w, "{}", text.join(","))
    }

    pub fn finish(mut self) -> Result<()> {
        self.w.flush()?;
        Ok(())
    }
}
