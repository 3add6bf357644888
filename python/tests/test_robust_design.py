"""The committed robust design (the ``ROBUST`` controller of experiments/cases.toml) meets its
bounds, checked by an independent simulation: the fmpy co-simulation of the packaged FMUs
(Gauss-Seidel master, the step and t_stop of cases.toml, nonlinear plant), metrics from
:mod:`heli_cosim.metrics`; gamma and the poles recomputed from the independent numpy assembly of
the loop (:mod:`heli_cosim.design_oracle`) with slycot ``ab13dd``.

Bounds (``heli_design::robust``, not the design's margins): overshoot <= 1 % per axis and both
axes settled (2 %) within ``SETTLING_BOUND`` s, for the paper's step r = [1, 1] and for the hardware
step r = [0.5, 1] with the amplifier limits 24 V / 15 V on (plant and controller), on the nominal
and the uniform x0.8 / x1.2 plants; the disturbance d = [1, 1] V from t = 3 s: |e| <= 2 % of r from
2 s after its onset; gamma >= 0.5; the loop stable (linear: every pole Re < 0 on the nominal, x0.8
and x1.2 models). The random plants of the box are checked through the Rust master
(crates/sweep/tests/robust_check.rs).
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from heli_cosim import cases, design_oracle, metrics, robust_plots
from heli_cosim.cases import EXPERIMENTS
from heli_cosim.cosim import load_fmu

#: The controller of experiments/cases.toml that holds the robust design: the FMU's defaults.
ROBUST = "pi_sfb_pio"
#: The bounds of the design.
OVERSHOOT_BOUND = 1.0
SETTLING_BOUND = 1.5
REJECTION_BAND = 0.02
MIN_GAMMA = 0.5

GAIN_NAMES = (
    [f"K1[{i},{j}]" for i in (1, 2) for j in (1, 2, 3, 4)]
    + ["kp[1]", "kp[2]", "ki[1]", "ki[2]"]
    + [f"Lp[{i},{j}]" for i in (1, 2, 3, 4) for j in (1, 2)]
    + [f"Li[{i},{j}]" for i in (1, 2) for j in (1, 2)]
)

PAPER = EXPERIMENTS.case("nominal")
HARDWARE_LIMITED = EXPERIMENTS.case("hardware_step_saturated")
DISTURBED = EXPERIMENTS.case("disturbance")


def scaled(case: cases.Case, factor: float) -> cases.Case:
    return case if factor == 1.0 else replace(case, key=f"{case.key}_x{factor}", parameter_scale=factor)


@lru_cache(maxsize=None)
def _run(plant_fmu: Path, controller_fmu: Path, case: cases.Case) -> cases.Run:
    return cases.run_case(plant_fmu, controller_fmu, case, "nonlinear", ROBUST)


def gain_vector(controller_fmu: Path) -> np.ndarray:
    """The gains the FMU ships as its defaults (its model description's start values)."""
    unit = load_fmu(controller_fmu)
    return np.array([float(unit.default(n)) for n in GAIN_NAMES])


def test_the_defaults_are_the_robust_design(controller_fmu: Path) -> None:
    """The FMU's defaults: mode pi_sfb_pio, the reference weights and anti-windup of the design."""
    unit = load_fmu(controller_fmu)
    assert EXPERIMENTS.controller(ROBUST).start_values() == {"mode": "pi_sfb_pio"}
    assert 0.0 < float(unit.default("b[1]")) < 1.0 and 0.0 < float(unit.default("b[2]")) < 1.0
    assert float(unit.default("T_aw")) > 0.0


def test_gamma_and_poles_from_an_independent_assembly(controller_fmu: Path) -> None:
    v = gain_vector(controller_fmu)
    for factor in (1.0, 0.8, 1.2):
        cl = design_oracle.pi_sfb_pio_loop(v, design_oracle.heli_matrices(factor))
        assert np.linalg.eigvals(cl.a).real.max() < 0.0, factor
    cl = design_oracle.pi_sfb_pio_loop(v, design_oracle.heli_matrices())
    j = design_oracle.hinf_ab13dd(design_oracle.t_wu(cl))[0]
    assert 1.0 / j >= MIN_GAMMA


@pytest.mark.parametrize("case", [PAPER, HARDWARE_LIMITED], ids=lambda c: c.key)
@pytest.mark.parametrize("factor", [1.0, 0.8, 1.2])
def test_overshoot_and_settling(plant_fmu: Path, controller_fmu: Path, case: cases.Case, factor: float) -> None:
    run = _run(plant_fmu, controller_fmu, scaled(case, factor))
    for axis in (run.metrics.pitch, run.metrics.yaw):
        assert axis.overshoot_percent <= OVERSHOOT_BOUND
        assert axis.settling_time is not None and axis.settling_time <= SETTLING_BOUND


@pytest.mark.parametrize("factor", [1.0, 0.8, 1.2])
def test_the_limits_hold_in_the_saturated_run(plant_fmu: Path, controller_fmu: Path, factor: float) -> None:
    tr = _run(plant_fmu, controller_fmu, scaled(HARDWARE_LIMITED, factor)).trajectory
    assert metrics.max_abs(tr["controller.V_p"]) <= 24.0
    assert metrics.max_abs(tr["controller.V_y"]) <= 15.0


def test_disturbance_rejected_within_two_seconds(plant_fmu: Path, controller_fmu: Path) -> None:
    run = _run(plant_fmu, controller_fmu, DISTURBED)
    t = run.trajectory.time
    assert DISTURBED.disturbance is not None
    late = t >= DISTURBED.disturbance.onset + 2.0 - 1e-9
    for axis, r in zip(("pitch", "yaw"), DISTURBED.reference):
        e = r - run.trajectory[f"plant.{axis}"]
        assert np.max(np.abs(e[late])) <= REJECTION_BAND * abs(r)


def test_pareto_front_of_the_trade_off(tmp_path: Path) -> None:
    """The front keeps the points no other point beats in both coordinates, by increasing x; the
    figure is written from a CSV of the design command's form."""
    x = np.array([1.0, 2.0, 0.5, 3.0, 2.0, 0.5])
    y = np.array([2.0, 1.0, 3.0, 0.5, 2.0, 4.0])
    front = robust_plots.pareto_front(x, y)
    assert [(x[i], y[i]) for i in front] == [(0.5, 3.0), (1.0, 2.0), (2.0, 1.0), (3.0, 0.5)]
    csv = tmp_path / "trade_off.csv"
    csv.write_text("# comment\novershoot_percent,settling_time,other_bounds_met\n0.5,1.8,1\n0.2,2.0,1\n3,1.6,0\n",
                   encoding="utf-8")
    os_, ts, ok = robust_plots.read(csv)
    assert list(ok) == [True, True, False] and ts[2] == 1.6
    out = tmp_path / "t.png"
    robust_plots.plot(csv, out, (0.5, 1.8))
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
