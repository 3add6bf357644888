"""Co-simulated closed loops against an independent monolithic simulation of the same loop.

The oracle, written here from the project's equations (not from the Rust code): the plant ODE
(nonlinear, or the linear design model), the controller ODE (PI + state feedback on the estimate
of a proportional-integral observer, or the LQR on the measured state) and the gravity
feed-forward, all in one state vector, integrated by scipy's DOP853 with rtol 1e-10, atol 1e-12.

Plant (x = [theta, psi, theta', psi'], voltages V = [V_p, V_y]):
    (J_p + m l^2) theta'' = K_pp V_p + K_py V_y - B_p theta' - m l^2 sin cos psi'^2 - m g l cos theta
    (J_y + m l^2 cos^2 theta) psi'' = K_yp V_p + K_yy V_y - B_y psi' + 2 m l^2 sin cos theta' psi'
  linear: the same without the sin/cos and gravity terms (cos = 1).
Controller (nominal model A, B; y = [theta, psi]; e = r - y):
    z' = e,  u = Kp e + Ki z - K1 xh,  xh' = A xh + B u + Lp (y - C xh) + B dh,  dh' = Li (y - C xh)
  or u = -K (x - [r; 0]); V = u + u_ff(theta) (nonlinear plant only) + d(t),
  u_ff(theta) = [[K_pp, K_py], [K_yp, K_yy]]^-1 [m g l cos theta; 0].

The master holds every input over a communication step, so the co-simulation is first-order
accurate: the deviation from the oracle halves when h halves, and the Richardson extrapolation
2 y(h/2) - y(h) cancels the first-order term.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from heli_cosim import cases, plant_oracle
from heli_cosim.cases import EXPERIMENTS
from heli_cosim.cosim import Trajectory, load_fmu, simulate
from heli_cosim.plant_oracle import PlantParams

Array = NDArray[np.float64]

# The oracle's data as the paper states it, written out here rather than read from
# experiments/cases.toml: the runs of the file's cases are compared with this statement of them.

#: The paper's plant parameters (eq. 9, plant_oracle's defaults): the nominal model of the
#: controller, and of the plant before the case's uniform scaling of the ten physical ones.
PAPER = PlantParams()
#: The paper's LQR gain (the FMU's default K_lqr).
LQR_K = np.array([[30.1, 1.1, 6.6, -0.2], [-0.05, 3.1, -1.5, 5.0]])
R = np.array([1.0, 1.0])
D = np.array([1.0, 1.0])
D_ONSET = 3.0

H = 1e-3


@dataclass(frozen=True)
class Gains:
    K1: Array
    kp: Array
    ki: Array
    Lp: Array
    Li: Array


#: The controller of the runs: the paper's method (its gains, plain PI: b = 1).
PAPER_METHOD = "paper"


def paper_gains() -> Gains:
    """The PI-SFB + PIO gains of the paper-method set (experiments/paper_set.json), the set the
    runs of ``PAPER_METHOD`` apply."""
    start = EXPERIMENTS.controller(PAPER_METHOD).start_values()
    assert start["b[1]"] == start["b[2]"] == 1.0  # the oracle's u = Kp e

    def mat(name: str, rows: int, cols: int) -> Array:
        return np.array(
            [[float(start[f"{name}[{i},{j}]"]) for j in range(1, cols + 1)] for i in range(1, rows + 1)]
        )

    def vec(name: str, n: int) -> Array:
        return np.array([float(start[f"{name}[{i}]"]) for i in range(1, n + 1)])

    return Gains(K1=mat("K1", 2, 4), kp=vec("kp", 2), ki=vec("ki", 2), Lp=mat("Lp", 4, 2), Li=mat("Li", 2, 2))


def plant_rhs(p: PlantParams, linear: bool, x: Array, v: Array) -> Array:
    """x' of the plant: the linear design model (v: deviations from the feed-forward) or the
    nonlinear equations (v: the motor voltages)."""
    return plant_oracle.linear_rhs(p, x, v) if linear else plant_oracle.nonlinear_rhs(p, x, v)


@dataclass(frozen=True)
class Loop:
    """One closed loop of the oracle; ``case_key`` names the matching case of cases.toml."""

    case_key: str
    plant_kind: str
    controller_kind: str
    scale: float
    disturbed: bool


def reference(loop: Loop, gains: Gains, t: Array) -> Array:
    """Oracle trajectory of [pitch, yaw] at the times t (shape (len(t), 2))."""
    plant = PAPER.scaled(loop.scale)
    nominal = PAPER
    linear = loop.plant_kind == "linear"
    a, b = plant_oracle.linear_matrices(nominal)
    lqr = loop.controller_kind == "lqr"

    def rhs(time: float, s: Array, d: Array) -> Array:
        x = s[:4]
        y = x[:2]
        ff = np.zeros(2) if linear else plant_oracle.gravity_feedforward(nominal, x[0])
        if lqr:
            u = -LQR_K @ (x - np.concatenate((R, np.zeros(2))))
            return plant_rhs(plant, linear, x, u + ff + d)
        z, xh, dh = s[4:6], s[6:10], s[10:12]
        e = R - y
        u = gains.kp * e + gains.ki * z - gains.K1 @ xh
        innovation = y - xh[:2]
        xh_dot = a @ xh + b @ u + gains.Lp @ innovation + b @ dh
        dh_dot = gains.Li @ innovation
        return np.concatenate((plant_rhs(plant, linear, x, u + ff + d), e, xh_dot, dh_dot))

    n = 4 if lqr else 12
    segments = [(0.0, D_ONSET, np.zeros(2)), (D_ONSET, float(t[-1]), D)] if loop.disturbed else [(0.0, float(t[-1]), np.zeros(2))]
    s0 = np.zeros(n)
    out = np.empty((len(t), 2))
    for t0, t1, d in segments:
        if t1 <= t0:
            continue
        sol = solve_ivp(rhs, (t0, t1), s0, method="DOP853", rtol=1e-10, atol=1e-12, dense_output=True, args=(d,))
        assert sol.success, sol.message
        mask = (t >= t0) & (t <= t1)
        out[mask] = sol.sol(t[mask])[:2].T
        s0 = sol.y[:, -1]
    return out


def cosim(plant_fmu: Path, controller_fmu: Path, loop: Loop, h: float, t_stop: float) -> Trajectory:
    case = EXPERIMENTS.case(loop.case_key)
    exp = cases.experiment(load_fmu(plant_fmu), case, loop.plant_kind, loop.controller_kind, h, t_stop)
    return simulate(plant_fmu, controller_fmu, exp)


def angles(tr: Trajectory) -> Array:
    return np.column_stack((tr["plant.pitch"], tr["plant.yaw"]))


#: The paper's cases as the SPEC states them: (key, parameter scale, disturbed).
CASES = [
    ("nominal", 1.0, False),
    ("disturbance", 1.0, True),
    ("uncertainty_plus20", 1.2, False),
    ("uncertainty_minus20", 0.8, False),
]
LOOPS = [
    Loop(key, plant, controller, scale, disturbed)
    for plant in ("nonlinear", "linear")
    for controller in (PAPER_METHOD, "lqr")
    for key, scale, disturbed in CASES
]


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
