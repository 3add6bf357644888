//! The options of the commands that run on the plants [first, first + count) of a plants file,
//! in process or on a Dask cluster (`heli_design evaluate`, `heli_design robust-runs`:
//! [`PlantsArgs`]), and the options that send runs to a cluster (`--scheduler` and what the
//! client needs: [`ClusterArgs`], also used by `--objective robust`). The Python that runs the
//! client is each command's `--python` (the top level's also serves `--bench`).

use std::path::PathBuf;

use anyhow::{Result, anyhow, bail};

use clap::Args;
use heli_design::evaluation::{self, Cluster, Plant};
use heli_models::cases;

#[derive(Args, Debug, Clone)]
pub struct ClusterArgs {
    /// Run on the Dask scheduler at this address (e.g. tcp://host:8786), through
    /// `python -m heli_cosim.dask_run`.
    #[arg(long)]
    pub scheduler: Option<String>,
    /// With --scheduler: the project's python/ folder (the package heli_cosim).
    #[arg(long, requires = "scheduler")]
    pub python_path: Option<PathBuf>,
    /// With --scheduler: options of the Dask client, e.g. "--ship shared" or "--shard-size 50".
    #[arg(long, requires = "scheduler", allow_hyphen_values = true, num_args = 1.., value_delimiter = ' ')]
    pub client_options: Vec<String>,
}

impl ClusterArgs {
    /// The cluster of `--scheduler` (None: run in process), whose client runs under `python`
    /// and whose workers run this binary.
    pub fn cluster(
        &self,
        python: &std::path::Path,
        controller: &'static cases::Controller,
    ) -> anyhow::Result<Option<Cluster>> {
        let Some(scheduler) = &self.scheduler else {
            return Ok(None);
        };
        Ok(Some(Cluster {
            scheduler: scheduler.clone(),
            python: python.to_path_buf(),
            python_path: self.python_path.clone().unwrap_or_else(|| {
                PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../python"))
            }),
            binary: std::env::current_exe()?,
            controller,
            options: self.client_options.clone(),
        }))
    }
}

/// The plants, the controller, the threads, the output and the cluster of a command that runs
/// on plants.
#[derive(Args, Debug)]
pub struct PlantsArgs {
    /// CSV file with the ten parameter names among its columns, one plant per row.
    #[arg(long, value_name = "FILE")]
    pub plants: PathBuf,
    /// Index of the first plant (rows counted from 0).
    #[arg(long, default_value_t = 0)]
    pub first: usize,
    /// Number of plants [default: to the end of the file].
    #[arg(long)]
    pub count: Option<usize>,
    /// The controller of experiments/cases.toml the start values apply to.
    #[arg(long, default_value = "pi_sfb_pio")]
    pub controller: String,
    /// Threads [default: every core].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write the output here instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub cluster: ClusterArgs,
    /// With --scheduler: the Python that has the pinned dask and distributed.
    #[arg(long, default_value = "python3", requires = "scheduler")]
    pub python: PathBuf,
}

impl PlantsArgs {
    pub fn controller(&self) -> Result<&'static cases::Controller> {
        cases::experiments()
            .controller(&self.controller)
            .map_err(|e| anyhow!(e))
    }

    /// Plants [first, first + count) of the plants file.
    pub fn plants(&self) -> Result<Vec<Plant>> {
        let mut plants = evaluation::read_plants(&self.plants).map_err(|e| anyhow!(e))?;
        let count = self
            .count
            .unwrap_or(plants.len().saturating_sub(self.first));
        if plants.get(self.first..self.first + count).is_none() {
            bail!(
                "plants {}..{} asked for, {} has {}",
                self.first,
                self.first + count,
                self.plants.display(),
                plants.len()
            );
        }
        plants.truncate(self.first + count);
        plants.drain(..self.first);
        Ok(plants)
    }

    /// The threads of an in-process run.
    pub fn threads(&self) -> usize {
        self.threads
            .unwrap_or_else(heli_design::robust::default_workers)
    }

    /// The cluster of `--scheduler`, if given.
    pub fn cluster(&self, controller: &'static cases::Controller) -> Result<Option<Cluster>> {
        self.cluster.cluster(&self.python, controller)
    }

    /// `text` to `--out`, or to stdout.
    pub fn write(&self, text: &str) -> Result<()> {
        match &self.out {
            Some(path) => {
                std::fs::write(path, text).map_err(|e| anyhow!("writing {}: {e}", path.display()))
            }
            None => {
                print!("{text}");
                Ok(())
            }
        }
    }
}
