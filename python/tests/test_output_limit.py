"""The controller's output limit and anti-windup (``saturation``, ``V_p_max``, ``V_y_max``,
``T_aw``) against an independent monolithic scipy model of the limited loop, and the defaults of
the new parameters.

Oracle: the closed loop of the linear plant and the controller written out here from the
documented equations (numpy), integrated over every communication step by scipy ``solve_ivp``
(DOP853, tight tolerances) with the co-simulation's zero-order hold: at each t_k the controller
reads y_k and r, its output u_k = Kp (b .* r - y_k) + Ki z - K1 xh is clamped,
V_k = clip(u_k + u_ff, +-V_max); an axis beyond its limit at t_k is "limited" over the step.
Over [t_k, t_k+1] with y_k, r, V_k held::

    u(t)   = Kp (b .* r - y_k) + Ki z - K1 xh                 (the unlimited law)
    u_obs  = V_k - u_ff on limited axes, u(t) on the others  (what drives the observer)
    z'     = r - y_k + [limited] (V_k - u_ff - u(t)) / (ki T_aw)   (T_aw = 0: no tracking term)
    xh'    = A xh + B u_obs + Lp (y_k - C xh) + B dh,  dh' = Li (y_k - C xh)
    x'     = A x + B V_k                                      (linear plant)
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from scipy.integrate import solve_ivp

from heli_cosim import cosim, design_oracle
from heli_cosim.cases import EXPERIMENTS
from heli_cosim.cosim import Experiment

#: The claims controller: its mode and its parameter set (gains, setpoint weights b, T_aw).
CLAIMS = EXPERIMENTS.controller("claims")
#: Limits below the amplifiers' so that both axes hit them with this set and step.
LIMITS = np.array([10.0, 8.0])
REFERENCE = np.array([0.5, 1.0])
STEP = 0.01
T_STOP = 1.0


def oracle(start: Mapping[str, float], t_aw: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, plant outputs [pitch, yaw] and controller outputs [V_p, V_y] of the limited loop."""
    a, b, c = design_oracle.heli_matrices()
    k1 = np.array([[start[f"K1[{i},{j}]"] for j in range(1, 5)] for i in (1, 2)])
    kp = np.array([start["kp[1]"], start["kp[2]"]])
    ki = np.array([start["ki[1]"], start["ki[2]"]])
    lp = np.array([[start[f"Lp[{i},{j}]"] for j in (1, 2)] for i in range(1, 5)])
    li = np.array([[start[f"Li[{i},{j}]"] for j in (1, 2)] for i in (1, 2)])
    bw = np.array([start["b[1]"], start["b[2]"]])
    times = np.arange(round(T_STOP / STEP) + 1) * STEP
    x, z, xh, dh = np.zeros(4), np.zeros(2), np.zeros(4), np.zeros(2)
    ys, vs = [], []
    for k, t in enumerate(times):
        y = c @ x
        u = kp * (bw * REFERENCE - y) + ki * z - k1 @ xh
        v = np.clip(u, -LIMITS, LIMITS)
        limited = np.abs(u) > LIMITS
        ys.append(y)
        vs.append(v)
        if k + 1 == len(times):
            break
        gain = np.where(limited & (t_aw > 0.0), 1.0 / (ki * t_aw) if t_aw > 0.0 else 0.0, 0.0)

        def rhs(_t: float, s: np.ndarray, y: np.ndarray = y, v: np.ndarray = v,
                limited: np.ndarray = limited, gain: np.ndarray = gain) -> np.ndarray:
            xs, zs, xhs, dhs = s[:4], s[4:6], s[6:10], s[10:12]
            u_now = kp * (bw * REFERENCE - y) + ki * zs - k1 @ xhs
            u_obs = np.where(limited, v, u_now)
            innovation = y - c @ xhs
            return np.concatenate([
                a @ xs + b @ v,
                REFERENCE - y + gain * (v - u_now),
                a @ xhs + b @ u_obs + lp @ innovation + b @ dhs,
                li @ innovation,
            ])

        s0 = np.concatenate([x, z, xh, dh])
        sol = solve_ivp(rhs, (t, t + STEP), s0, method="DOP853", rtol=1e-11, atol=1e-13)
        s1 = sol.y[:, -1]
        x, z, xh, dh = s1[:4], s1[4:6], s1[6:10], s1[10:12]
    return times, np.array(ys), np.array(vs)


@pytest.mark.parametrize("t_aw", [0.05, 0.0], ids=["back-calculation", "no-anti-windup"])
def test_limited_loop_matches_the_monolithic_model(plant_fmu: Path, controller_fmu: Path, t_aw: float) -> None:
    limits = {"V_p_max": float(LIMITS[0]), "V_y_max": float(LIMITS[1])}
    start: dict[str, cosim.Value] = {
        **CLAIMS.start_values(), "gravity_ff": False, "saturation": True, "T_aw": t_aw, **limits
    }
    exp = Experiment(
        plant_start={"linear": True, "saturation": True, **limits},
        controller_start=start,
        reference=lambda t: (float(REFERENCE[0]), float(REFERENCE[1])),
        t_stop=T_STOP,
        step=STEP,
    )
    tr = cosim.simulate(plant_fmu, controller_fmu, exp)
    assert CLAIMS.parameter_set is not None
    times, ys, vs = oracle(CLAIMS.parameter_set.controller_start, t_aw)
    np.testing.assert_allclose(tr.time, times, atol=1e-12)
    # Both axes hit their limits in this run, so every branch of the limited step is used.
    assert np.any(np.abs(vs[:, 0]) == LIMITS[0]) and np.any(np.abs(vs[:, 1]) == LIMITS[1])
    np.testing.assert_allclose(tr["controller.V_p"], vs[:, 0], rtol=0, atol=1e-7)
    np.testing.assert_allclose(tr["controller.V_y"], vs[:, 1], rtol=0, atol=1e-7)
    np.testing.assert_allclose(tr["plant.pitch"], ys[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr["plant.yaw"], ys[:, 1], rtol=0, atol=1e-9)
    # On the linear plant the feed-forward is off, so the limited u is V itself.
    np.testing.assert_array_equal(tr["controller.u_p"], tr["controller.V_p"])


def test_new_parameters_and_their_defaults(controller_fmu: Path) -> None:
    md = read_model_description(str(controller_fmu), validate=True)
    by_name = {v.name: v for v in md.modelVariables}
    expected = {"saturation": "false", "V_p_max": "24.0", "V_y_max": "15.0"}
    for name, start in expected.items():
        var = by_name[name]
        assert var.causality == "parameter" and var.variability == "fixed"
        assert str(var.start).lower() == start
    # b and T_aw default to the robust design's (0 < b < 1, T_aw > 0); the paper-method set
    # restores the plain PI of the paper (b = 1) with T_aw = 0.05 s.
    for name in ("b[1]", "b[2]", "T_aw"):
        var = by_name[name]
        assert var.causality == "parameter" and var.variability == "fixed"
    assert all(0.0 < float(str(by_name[n].start)) < 1.0 for n in ("b[1]", "b[2]"))
    assert float(str(by_name["T_aw"].start)) > 0.0
    paper = EXPERIMENTS.controller("paper").start_values()
    assert (paper["b[1]"], paper["b[2]"], paper["T_aw"]) == (1.0, 1.0, 0.05)
