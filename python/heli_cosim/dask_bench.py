"""The sweep on a local Dask cluster against the plain local run of the same sweep: wall time,
CPU time, and whether samples.csv is the same file (docs/performance.md).

The local run is ``heli_sweep sweep --workers W``; the cluster run is a
``distributed.LocalCluster`` of W worker processes with one thread each, driven by
:func:`heli_cosim.dask_run.main` (binary and FMUs uploaded). Wall time is from the start of the
command (the cluster's start and stop excluded, the client's connection included) to its
summary; CPU time is user + system time of every process of the run, the scheduler's, the
client's and the workers' included.

Usage: ``python -m heli_cosim.dask_bench --binary target/release/heli_sweep --dist dist
--workers 2 [heli_sweep sweep options, --samples required]``.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from dask import config as dask_config
from distributed import LocalCluster

from heli_cosim import dask_run


def cpu_seconds() -> float:
    """User + system time of this process and of its waited-for descendants."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", type=Path, required=True)
    parser.add_argument("--dist", type=Path, default=Path("dist"))
    parser.add_argument("--workers", type=int, default=2)
    args, sweep = parser.parse_known_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        local, dask = Path(tmp, "local"), Path(tmp, "dask")
        c0, t0 = cpu_seconds(), time.monotonic()
        subprocess.run([str(args.binary), "--dist", str(args.dist), "sweep", *sweep, "--workers",
                        str(args.workers), "--out", str(local)], check=True, stdout=subprocess.DEVNULL)  # fmt: skip
        local_wall, local_cpu = time.monotonic() - t0, cpu_seconds() - c0
        c0 = cpu_seconds()
        # The workers run without Dask's statistical profiler (docs/sweep.md recommends the same
        # for a sweep cluster: it samples every worker thread 100 times a second).
        with dask_config.set({"distributed.worker.profile.enabled": False}), \
                LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None) as c:
            t0 = time.monotonic()
            status = dask_run.main(["sweep", "--scheduler", c.scheduler_address, "--binary", str(args.binary),
                                    "--dist", str(args.dist), *sweep, "--out", str(dask)])  # fmt: skip
            dask_wall = time.monotonic() - t0
        dask_cpu = cpu_seconds() - c0
        if status != 0:
            sys.exit(status)
        same = (local / "samples.csv").read_bytes() == (dask / "samples.csv").read_bytes()
    print("| run | wall time (s) | CPU time (s) |")
    print("|---|---|---|")
    print(f"| heli_sweep sweep --workers {args.workers} | {local_wall:.1f} | {local_cpu:.1f} |")
    print(f"| LocalCluster of {args.workers} workers x 1 thread | {dask_wall:.1f} | {dask_cpu:.1f} |")
    print(f"overhead: wall {100 * (dask_wall / local_wall - 1):+.1f} %, CPU {100 * (dask_cpu / local_cpu - 1):+.1f} %;"
          f" samples.csv {'identical' if same else 'DIFFERENT'}")  # fmt: skip


if __name__ == "__main__":
    main()
