"""The trade-off of the robust design: worst-case overshoot against worst-case 2 % settling time.

Reads the CSV of ``cargo xtask design --objective robust --trade-off PATH`` (every candidate of
the design's last round, on that round's scenario set of plants: ``overshoot_percent``,
``settling_time``, ``other_bounds_met``) and draws every candidate, the candidates that meet the
other bounds (rejection, gamma, voltage), their Pareto front (no other such candidate has both a
smaller worst overshoot and a smaller worst settling time) and the bounds (1 %, 1.5 s).

Usage: ``python -m heli_cosim.robust_plots trade_off.csv --out docs/figures/robust_tradeoff.png
[--chosen OVERSHOOT,SETTLING]`` (the chosen design's worst case on the check plants).
"""

from __future__ import annotations

import argparse
import csv
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

Array = NDArray[np.float64]

#: The design's bounds (heli_design::robust::BOUNDS).
OVERSHOOT_BOUND = 1.0
SETTLING_BOUND = 1.5


def read(path: Path) -> tuple[Array, Array, NDArray[np.bool_]]:
    """(worst overshoot %, worst settling time s, other bounds met) of every candidate."""
    with path.open(encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(line for line in f if not line.startswith("#"))]
    os_ = np.array([float(r["overshoot_percent"]) for r in rows])
    ts = np.array([float(r["settling_time"]) for r in rows])
    ok = np.array([r["other_bounds_met"] == "1" for r in rows])
    return os_, ts, ok


def pareto_front(x: Array, y: Array) -> NDArray[np.int64]:
    """Indices of the points no other point dominates (<= in both, < in one), by increasing x."""
    order = np.lexsort((y, x))
    front: list[int] = []
    best_y = np.inf
    for i in order:
        if y[i] < best_y:
            front.append(int(i))
            best_y = float(y[i])
    return np.array(front, dtype=np.int64)


def plot(path: Path, out: Path, chosen: tuple[float, float] | None) -> None:
    os_, ts, ok = read(path)
    fig, ax = plt.subplots(figsize=(7.0, 4.8), constrained_layout=True)
    ax.scatter(ts[~ok], os_[~ok], s=6, color="0.75", label="candidates failing another bound")
    ax.scatter(ts[ok], os_[ok], s=8, color="tab:blue", label="candidates meeting the other bounds")
    if ok.any():
        idx = np.flatnonzero(ok)[pareto_front(os_[ok], ts[ok])]
        idx = idx[np.argsort(ts[idx])]
        ax.step(ts[idx], os_[idx], where="post", color="tab:red", label="Pareto front (worst cases)")
    ax.axhline(OVERSHOOT_BOUND, color="k", ls="--", lw=0.8)
    ax.axvline(SETTLING_BOUND, color="k", ls="--", lw=0.8)
    ax.text(SETTLING_BOUND, ax.get_ylim()[1], " 1.5 s", va="top", fontsize=8)
    if chosen is not None:
        ax.plot(chosen[1], chosen[0], "*", ms=14, color="tab:green",
                label="chosen design, worst case on the check plants")
    ax.set_xlabel("worst-case 2 % settling time over plants, runs and axes (s)")
    ax.set_ylabel("worst-case overshoot (%)")
    ax.set_title("Robust design: overshoot against settling time on the +-20 % box")
    ax.legend(fontsize=8, loc="upper right")
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("csv", type=Path)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--chosen", type=str, default=None, help="OVERSHOOT,SETTLING of the chosen design")
    a = p.parse_args(argv)
    chosen = None
    if a.chosen is not None:
        o, s = (float(v) for v in a.chosen.split(","))
        chosen = (o, s)
    plot(a.csv, a.out, chosen)


if __name__ == "__main__":
    main()
