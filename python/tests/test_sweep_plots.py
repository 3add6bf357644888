"""The sweep's plotting and its choice of the most influential parameter.

The oracle of the choice is constructed data: a synthetic samples.csv in which the settling time
is a strictly increasing function of one parameter and independent of the others, so that
parameter has rho = 1 and must be chosen; and one whose settling time decreases in another
parameter (rho = -1: the sign must not matter). The same data pins the settling-time plot: its
one never-settled and one unstable run must be drawn apart from the settled ones, never at a
settling time. A last test runs the real binary on a tiny sweep and plots its CSV, so that the
columns written by Rust and read here stay in step.
"""

from __future__ import annotations

import csv
import math
import subprocess
from pathlib import Path

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest
from numpy.typing import NDArray

from heli_cosim import sweep_plots
from heli_cosim.report import ModelDefaults
from heli_cosim.rust_binaries import sweep_binary
from heli_cosim.sweep_plots import PARAMETERS

NOMINAL = (0.204, 0.0068, 0.0219, 0.072, 0.8, 0.318, 0.038, 0.043, 1.387, 0.186)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _columns() -> list[str]:
    axis = ["rise_time", "settling_time", "overshoot", "ise", "iae", "window_ise", "window_max_error"]
    cols = ["sample", "controller", *PARAMETERS, "stable", "end_time"]
    for a in ("pitch", "yaw"):
        cols += [f"{a}_{c}" for c in axis]
    return cols + ["peak_V_p", "peak_V_y"]


def _write_synthetic(path: Path, n: int = 60) -> None:
    """Controller "a": settling time increases with K_yy; controller "b": decreases with B_y.
    The last sample of "a" never settles (inf) and has the largest K_yy; the last of "b" is
    unstable (nan metrics) and has the smallest B_y: both stay at the end of the monotone
    order, so |rho| = 1 exactly."""
    rng = np.random.default_rng(5)
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(_columns())
        for controller, key, sign in (("a", "K_yy", 1.0), ("b", "B_y", -1.0)):
            for i in range(n):
                params = [p * (1 + rng.uniform(-0.2, 0.2)) for p in NOMINAL]
                if i == n - 1:
                    params[PARAMETERS.index(key)] = NOMINAL[PARAMETERS.index(key)] * (1 + sign * 0.25)
                x = params[PARAMETERS.index(key)] / NOMINAL[PARAMETERS.index(key)]
                settle = 2.0 + sign * 3.0 * (x - 1.0)
                stable = not (controller == "b" and i == n - 1)
                pitch_settle = 0.5 * settle
                yaw_settle = math.inf if (controller == "a" and i == n - 1) else settle
                axis_p = [0.3, pitch_settle, 2.0, 0.1, 0.2, math.nan, math.nan]
                axis_y = [0.4, yaw_settle, 20.0, 0.3, 0.8, math.nan, math.nan]
                metrics = axis_p + axis_y + [100.0, 80.0]
                if not stable:
                    metrics = [math.nan] * len(metrics)
                w.writerow([i, controller, *params, int(stable), 10.0, *metrics])


def test_most_influential_parameter_of_constructed_data(tmp_path: Path) -> None:
    csv_path = tmp_path / "samples.csv"
    _write_synthetic(csv_path)
    groups = sweep_plots.read_samples(csv_path)
    assert list(groups) == ["a", "b"]
    assert sweep_plots.most_influential(groups["a"]) == "K_yy"
    assert sweep_plots.most_influential(groups["b"]) == "B_y"
    # Unsettled and unstable runs rank last, where the monotone relation puts them: |rho| = 1.
    assert sweep_plots.settling_correlations(groups["a"])["K_yy"] == pytest.approx(1.0, abs=1e-12)
    assert sweep_plots.settling_correlations(groups["b"])["B_y"] == pytest.approx(-1.0, abs=1e-12)
    assert math.isinf(groups["a"].slower_settling_time()[-1])
    assert math.isinf(groups["b"].slower_settling_time()[-1])


def test_plots_are_written(tmp_path: Path) -> None:
    csv_path = tmp_path / "samples.csv"
    _write_synthetic(csv_path)
    written = sweep_plots.make_plots(csv_path, tmp_path / "plots")
    names = sorted(p.name for p in written)
    assert names == ["histograms_a.png", "histograms_b.png", "settling_vs_parameter.png"]
    for p in written:
        assert p.read_bytes()[:8] == PNG_SIGNATURE


def _offsets(collection: Any) -> NDArray[np.float64]:
    return np.asarray(collection.get_offsets(), dtype=np.float64).reshape(-1, 2)


def test_settling_plot_draws_unsettled_runs_apart(tmp_path: Path) -> None:
    """Only settled runs are on the settling-time axes, at their settling time; the run that
    never settles ("a") and the unstable one ("b") are in the band above, in their own rows,
    counted in the legend; the x axis names the parameter's unit from the plant's model
    description, and the top axis is the factor of its nominal value."""
    csv_path = tmp_path / "samples.csv"
    _write_synthetic(csv_path)
    groups = sweep_plots.read_samples(csv_path)
    plant = ModelDefaults.read(sweep_plots.PLANT_DESCRIPTION)
    fig, panels = sweep_plots.draw_settling_vs_parameter(list(groups.values()), plant)
    try:
        assert [(p.controller, p.parameter) for p in panels] == [("a", "K_yy"), ("b", "B_y")]
        for panel, samples, row in zip(panels, groups.values(), ("not_settled", "unstable")):
            assert panel.parameter is not None
            by_gid = {c.get_gid(): c for c in (*panel.main.collections, *panel.band.collections)}
            t = samples.slower_settling_time()
            settled = np.isfinite(t)
            main = _offsets(by_gid["settled"])
            assert by_gid["settled"] in panel.main.collections
            np.testing.assert_array_equal(main[:, 0], samples[panel.parameter][settled])
            np.testing.assert_array_equal(main[:, 1], t[settled])
            assert np.all(np.isfinite(main)) and main[:, 1].max() < 10.0
            apart = _offsets(by_gid[row])
            assert by_gid[row] in panel.band.collections
            assert apart.shape == (1, 2)  # the last sample of each controller
            assert apart[0, 0] == samples[panel.parameter][-1]
            other = "unstable" if row == "not_settled" else "not_settled"
            assert _offsets(by_gid[other]).shape[0] == 0
            legend = panel.main.get_legend()
            assert legend is not None
            labels = [t.get_text() for t in legend.get_texts()]
            assert f"settled ({len(samples) - 1})" in labels
            word = "not settled" if row == "not_settled" else "unstable"
            assert any(label.startswith(word) and label.endswith("(1)") for label in labels)
            unit = plant.units[panel.parameter]
            assert panel.main.get_xlabel() == f"{panel.parameter} ({unit})"
            assert unit in ("N.m/V", "N.m.s/rad")
            nominal = NOMINAL[PARAMETERS.index(panel.parameter)]
            assert plant.values[panel.parameter] == nominal
            top = [a for a in panel.band.child_axes if f"/ nominal ({nominal:g} {unit})" in a.get_xlabel()]
            assert len(top) == 1
    finally:
        plt.close(fig)


def test_plots_of_a_real_tiny_sweep(project_root: Path, plant_fmu: Path, tmp_path: Path) -> None:
    """4 samples x the default controllers, 1 s each: the binary's CSV is read and plotted."""
    binary = sweep_binary(project_root)
    out = tmp_path / "sweep"
    subprocess.run(
        [str(binary), "--dist", str(plant_fmu.parent), "sweep", "--samples", "4", "--t-stop", "1",
         "--workers", "2", "--seed", "3", "--out", str(out)],
        check=True, capture_output=True,
    )  # fmt: skip
    groups = sweep_plots.read_samples(out / "samples.csv")
    assert sorted(groups) == ["claims", "lqr", "paper", "pi_sfb_pio"]
    assert all(len(g) == 4 for g in groups.values())
    assert (out / "summary.md").is_file()
    written = sweep_plots.make_plots(out / "samples.csv", out)
    assert all(p.read_bytes()[:8] == PNG_SIGNATURE for p in written)
