"""An independent monolithic simulation of the closed loop plant + controller.

Written from the project's equations (not from the Rust code): the plant ODE (nonlinear, or the
linear design model), the controller ODE (PI + state feedback on the estimate of a
proportional-integral observer, or the LQR on the measured state) and the gravity feed-forward,
all in one state vector, integrated by scipy's DOP853 with rtol 1e-10, atol 1e-12 and restarted
at the disturbance onset.

Plant (x = [theta, psi, theta', psi'], voltages V = [V_p, V_y]):
    (J_p + m l^2) theta'' = K_pp V_p + K_py V_y - B_p theta' - m l^2 sin cos psi'^2 - m g l cos theta
    (J_y + m l^2 cos^2 theta) psi'' = K_yp V_p + K_yy V_y - B_y psi' + 2 m l^2 sin cos theta' psi'
  linear: the same without the sin/cos and gravity terms (cos = 1).
Controller (nominal model A, B; y = [theta, psi]; e = r - y):
    z' = e,  u = Kp e + Ki z - K1 xh,  xh' = A xh + B u + Lp (y - C xh) + B dh,  dh' = Li (y - C xh)
  or u = -K (x - [r; 0]); V = u + u_ff(theta) (nonlinear plant only) + d(t),
  u_ff(theta) = [[K_pp, K_py], [K_yp, K_yy]]^-1 [m g l cos theta; 0].

The co-simulation tests (test_cosim_closed_loop.py) and the Model Exchange closed loop
(test_me_closed_loop.py) compare the FMUs' runs with it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from heli_cosim import plant_oracle
from heli_cosim.cases import EXPERIMENTS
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
