"""Co-simulated closed loops against an independent monolithic simulation of the same loop
(:mod:`heli_cosim.closed_loop_oracle`: the plant, controller and feed-forward equations in one
state vector, integrated by scipy's DOP853).

The master holds every input over a communication step, so the co-simulation is first-order
accurate: the deviation from the oracle halves when h halves, and the Richardson extrapolation
2 y(h/2) - y(h) cancels the first-order term.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from heli_cosim import cases
from heli_cosim.cases import EXPERIMENTS
from heli_cosim.closed_loop_oracle import D_ONSET, LOOPS, Loop, paper_gains, reference
from heli_cosim.cosim import Trajectory, load_fmu, simulate

Array = NDArray[np.float64]

#: The communication step of the runs (and its half, for the order check).
H = 1e-3


def cosim(plant_fmu: Path, controller_fmu: Path, loop: Loop, h: float, t_stop: float) -> Trajectory:
    case = EXPERIMENTS.case(loop.case_key)
    exp = cases.experiment(load_fmu(plant_fmu), case, loop.plant_kind, loop.controller_kind, h, t_stop)
    return simulate(plant_fmu, controller_fmu, exp)


def angles(tr: Trajectory) -> Array:
    return np.column_stack((tr["plant.pitch"], tr["plant.yaw"]))


def order_check(
    t: Array, y_h: Array, y_h2: Array, ref: Array, window: NDArray[np.bool_]
) -> tuple[float, float, float]:
    """(deviation at h, deviation at h/2, deviation of 2 y(h/2) - y(h)), max over the window."""
    dev_h = float(np.max(np.abs(y_h - ref)[window]))
    dev_h2 = float(np.max(np.abs(y_h2 - ref)[window]))
    extrapolated = float(np.max(np.abs(2 * y_h2 - y_h - ref)[window]))
    return dev_h, dev_h2, extrapolated


@pytest.mark.parametrize("loop", LOOPS, ids=lambda lp: f"{lp.plant_kind}-{lp.case_key}-{lp.controller_kind}")
def test_cosimulation_is_first_order_and_extrapolates_to_the_oracle(
    plant_fmu: Path, controller_fmu: Path, loop: Loop
) -> None:
    t_stop = 6.0 if loop.disturbed else 4.0
    coarse = cosim(plant_fmu, controller_fmu, loop, H, t_stop)
    fine = cosim(plant_fmu, controller_fmu, loop, H / 2, t_stop)
    t = coarse.time
    np.testing.assert_allclose(fine.time[::2], t, rtol=0, atol=1e-12)
    ref = reference(loop, paper_gains(), t)
    y_h = angles(coarse)
    y_h2 = angles(fine)[::2]
    windows = {"whole run": np.ones(len(t), dtype=bool)}
    if loop.disturbed:
        windows["after the disturbance"] = t >= D_ONSET
    for name, window in windows.items():
        dev_h, dev_h2, extrapolated = order_check(t, y_h, y_h2, ref, window[:, None] & np.ones((1, 2), dtype=bool))
        print(
            f"{loop.plant_kind}/{loop.case_key}/{loop.controller_kind} ({name}): dev(h) = {dev_h:.3e} rad, "
            f"dev(h/2) = {dev_h2:.3e} rad, ratio = {dev_h / dev_h2:.4f}, extrapolated = {extrapolated:.3e} rad"
        )
        assert dev_h / dev_h2 == pytest.approx(2.0, abs=0.1), name
        assert extrapolated < 1e-4, name
        # the co-simulation is a faithful picture of the loop at h = 1 ms already
        assert dev_h < 2e-2, name


def test_any_step_size_converges_like_h(plant_fmu: Path, controller_fmu: Path) -> None:
    """h = 0.7 ms does not divide the stop time (the last step is 0.2 ms); the error still scales
    like h: y(h) = y* + c h + O(h^2), so (h1 y(h2) - h2 y(h1)) / (h1 - h2) matches the oracle."""
    loop = LOOPS[0]
    t_stop = 4.0
    h1, h2 = 1e-3, 7e-4
    run1 = cosim(plant_fmu, controller_fmu, loop, h1, t_stop)
    run2 = cosim(plant_fmu, controller_fmu, loop, h2, t_stop)
    assert run2.time[-1] == t_stop
    assert run2.time[-1] - run2.time[-2] == pytest.approx(2e-4, abs=1e-12)
    ref1 = reference(loop, paper_gains(), run1.time)
    ref2 = reference(loop, paper_gains(), run2.time)
    dev1 = float(np.max(np.abs(angles(run1) - ref1)))
    dev2 = float(np.max(np.abs(angles(run2) - ref2)))
    print(f"dev(1 ms) = {dev1:.3e}, dev(0.7 ms) = {dev2:.3e}, ratio = {dev2 / dev1:.4f}")
    assert dev2 / dev1 == pytest.approx(h2 / h1, abs=0.05)
    # common communication points: multiples of 7 ms
    k1 = np.arange(0, len(run1.time), 7)
    k2 = np.arange(0, len(run2.time) - 1, 10)[: len(k1)]
    np.testing.assert_allclose(run1.time[k1], run2.time[k2], rtol=0, atol=1e-9)
    extrapolated = (h1 * angles(run2)[k2] - h2 * angles(run1)[k1]) / (h1 - h2)
    assert float(np.max(np.abs(extrapolated - ref1[k1]))) < 1e-4


def test_jacobi_master_is_first_order_too(plant_fmu: Path, controller_fmu: Path) -> None:
    """The Jacobi scheme (used by fmpy.ssp) converges to the same closed loop, also like h."""
    loop = LOOPS[0]
    case = EXPERIMENTS.case(loop.case_key)
    runs = []
    for h in (H, H / 2):
        exp = cases.experiment(load_fmu(plant_fmu), case, loop.plant_kind, loop.controller_kind, h, 4.0)
        runs.append(simulate(plant_fmu, controller_fmu, exp, scheme="jacobi"))
    t = runs[0].time
    ref = reference(loop, paper_gains(), t)
    window = np.ones((len(t), 2), dtype=bool)
    dev_h, dev_h2, extrapolated = order_check(t, angles(runs[0]), angles(runs[1])[::2], ref, window)
    print(f"jacobi: dev(h) = {dev_h:.3e}, dev(h/2) = {dev_h2:.3e}, ratio = {dev_h / dev_h2:.4f}, extrapolated = {extrapolated:.3e}")
    assert dev_h / dev_h2 == pytest.approx(2.0, abs=0.1)
    assert extrapolated < 1e-4
