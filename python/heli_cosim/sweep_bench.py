"""One closed loop of the nominal case on the nonlinear plant (t_stop and h of
``experiments/cases.toml``) in the fmpy driver against the Rust master, per controller: seconds
per run, per closed-loop step (one communication step of both FMUs: 2 fmi2GetReal, 2 fmi2SetReal,
2 fmi2DoStep) and their ratio, measured in the same invocation.

The fmpy figure is the mean of ``--repeats`` runs of :func:`heli_cosim.cosim.simulate` (the FMUs
extracted once beforehand, instantiation included in each run as the driver does it). The Rust
figure comes from ``heli_sweep sweep --spread 0`` on one worker (every sample is the nominal plant;
reset, initialization and the metrics included), from the runs per second it reports.

Usage: ``python -m heli_cosim.sweep_bench --dist dist [--repeats 3] [--rust-runs 50]
[--controller pi_sfb_pio --controller lqr ...]`` (every controller of the file by default).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from heli_cosim import cases
from heli_cosim.cases import EXPERIMENTS
from heli_cosim.cosim import load_fmu, simulate
from heli_cosim.rust_binaries import sweep_binary

_RATE = re.compile(r"([0-9.]+) runs/s per worker")


def fmpy_seconds_per_run(dist: Path, controller: str, repeats: int) -> float:
    plant, ctrl = dist / "heli_plant.fmu", dist / "heli_controller.fmu"
    case = EXPERIMENTS.case("nominal")
    exp = cases.experiment(load_fmu(plant), case, "nonlinear", controller)
    load_fmu(ctrl)
    t0 = time.perf_counter()
    for _ in range(repeats):
        simulate(plant, ctrl, exp)
    return (time.perf_counter() - t0) / repeats


def rust_seconds_per_run(binary: Path, dist: Path, controller: str, runs: int) -> float:
    with tempfile.TemporaryDirectory() as out:
        done = subprocess.run(
            [str(binary), "--dist", str(dist), "sweep", "--samples", str(runs), "--spread", "0",
             "--workers", "1", "--controllers", controller, "--case", "nominal",
             "--plant", "nonlinear", "--t-stop", repr(EXPERIMENTS.t_stop),
             "--step", repr(EXPERIMENTS.step), "--out", out],
            check=True, capture_output=True, text=True,
        )  # fmt: skip
    match = _RATE.search(done.stdout)
    if match is None:
        raise RuntimeError(f"no rate in the output of heli_sweep:\n{done.stdout}")
    return 1.0 / float(match.group(1))


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dist", type=Path, default=Path("dist"))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rust-runs", type=int, default=50)
    parser.add_argument("--controller", action="append", choices=EXPERIMENTS.controller_names)
    args = parser.parse_args(argv)
    dist = args.dist.resolve()
    binary = sweep_binary(Path(__file__).resolve().parents[2])
    run = f"{EXPERIMENTS.t_stop:g} s run"
    steps = round(EXPERIMENTS.t_stop / EXPERIMENTS.step)
    print(
        f"| controller | fmpy driver (s / {run}) | Rust master (s / {run}) "
        f"| fmpy (us / step) | Rust (ns / step) | ratio |"
    )
    print("|---|---|---|---|---|---|")
    for name in args.controller or EXPERIMENTS.controller_names:
        py = fmpy_seconds_per_run(dist, name, args.repeats)
        rs = rust_seconds_per_run(binary, dist, name, args.rust_runs)
        print(
            f"| {name} | {py:.3f} | {rs:.5f} | {py / steps * 1e6:.1f} "
            f"| {rs / steps * 1e9:.0f} | {py / rs:.0f} |"
        )


if __name__ == "__main__":
    main()
