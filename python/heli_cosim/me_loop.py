"""The closed loop ``heli_plant.fmu`` + ``heli_controller.fmu`` as two Model Exchange FMUs
integrated together by one adaptive solver (scipy's ``solve_ivp``).

No zero-order hold: the solver owns one state vector s = [plant states (4); controller states
(8)] and, at every evaluation of s' at (t, s), the signals flow through the FMUs' C interfaces
exactly as in the continuous-time loop::

    fmi2SetTime, fmi2SetContinuousStates        (both FMUs, from t and s)
    y = plant outputs                           (no direct feed-through)
    controller inputs = y, r(t);  V = controller outputs   (direct feed-through)
    plant inputs = V, d(t)
    s' = [plant derivatives; controller derivatives]        (fmi2GetDerivatives)

so the result converges to the exact closed loop as the solver's tolerance shrinks, unlike a
co-simulation, whose error is O(h). The exogenous signals may jump only at the experiment's
``breakpoints``: the solver restarts there, and on each segment the signals are read on the
segment (at its end, their left limit).

Recorded like :func:`heli_cosim.cosim.simulate` (same names, at the same communication points
``0, h, ..., t_stop``, from the solver's dense output), so the two can be compared sample by
sample and measured with the same metrics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from heli_cosim.cosim import (
    DISTURBANCES,
    MEASUREMENTS,
    REFERENCES,
    VOLTAGES,
    Experiment,
    Slave,
    Trajectory,
    communication_points,
    load_fmu,
)

Array = NDArray[np.float64]

#: Default tolerances of the solver: far below the 1e-7 rad the tests ask for.
RTOL = 1e-10
ATOL = 1e-12


@dataclass
class _Loop:
    """The two Model Exchange instances and the value references of the connections."""

    plant: Slave
    controller: Slave
    experiment: Experiment

    def __post_init__(self) -> None:
        self.n_plant = self.plant.n_states()
        self.n_controller = self.controller.n_states()
        self.p_out_names = self.plant.unit.names("output")
        self.c_out_names = self.controller.unit.names("output")
        self.p_out = self.plant.vrs(self.p_out_names)
        self.c_out = self.controller.vrs(self.c_out_names)
        self.measured = [self.p_out_names.index(n) for n in MEASUREMENTS]
        self.voltages = [self.c_out_names.index(n) for n in VOLTAGES]
        self.c_in = self.controller.vrs(MEASUREMENTS + REFERENCES)
        self.p_in = self.plant.vrs(VOLTAGES + DISTURBANCES)

    def initial_state(self) -> Array:
        return np.concatenate((self.plant.states(), self.controller.states()))

    def connect(self, t: float, s: Array, signal_time: float) -> tuple[list[float], list[float], list[float], list[float]]:
        """Set time, states and every input at (t, s), the signals read at ``signal_time``;
        return (plant outputs, controller inputs, controller outputs, plant inputs)."""
        r = self.experiment.reference(signal_time)
        d = self.experiment.disturbance(signal_time)
        for unit, states in ((self.plant, s[: self.n_plant]), (self.controller, s[self.n_plant :])):
            unit.set_time(t)
            unit.set_states(states)
        y_all = self.plant.get_real(self.p_out)
        c_inputs = [y_all[i] for i in self.measured] + [r[0], r[1]]
        self.controller.set_real(self.c_in, c_inputs)
        u_all = self.controller.get_real(self.c_out)
        p_inputs = [u_all[i] for i in self.voltages] + [d[0], d[1]]
        self.plant.set_real(self.p_in, p_inputs)
        return y_all, c_inputs, u_all, p_inputs

    def rhs(self, segment_end: float) -> Callable[[float, Array], Array]:
        """s' on a segment that ends at ``segment_end`` (the signals' left limit there)."""
        before_end = float(np.nextafter(segment_end, -np.inf))

        def f(t: float, s: Array) -> Array:
            self.connect(t, s, min(t, before_end))
            return np.concatenate((self.plant.derivatives(), self.controller.derivatives()))

        return f


def segments(t_stop: float, breakpoints: tuple[float, ...]) -> list[tuple[float, float]]:
    """[0, t_stop] cut at the breakpoints inside it."""
    cuts = sorted({b for b in breakpoints if 0.0 < b < t_stop})
    edges = [0.0, *cuts, t_stop]
    return list(zip(edges[:-1], edges[1:]))


def simulate_me(
    plant_fmu: Path,
    controller_fmu: Path,
    experiment: Experiment,
    *,
    method: str = "DOP853",
    rtol: float = RTOL,
    atol: float = ATOL,
    jacobian: bool = False,
) -> Trajectory:
    """Run the closed loop of the two FMUs as Model Exchange with ``solve_ivp`` (``method``,
    ``rtol``, ``atol``); ``jacobian=True`` hands implicit methods (Radau, BDF, LSODA) the loop's
    Jacobian, assembled from ``fmi2GetDirectionalDerivative`` of both FMUs."""
    plant = Slave(load_fmu(plant_fmu), "plant", "ModelExchange")
    try:
        controller = Slave(load_fmu(controller_fmu), "controller", "ModelExchange")
        try:
            plant.initialize(experiment.plant_start, 0.0, experiment.t_stop)
            controller.initialize(experiment.controller_start, 0.0, experiment.t_stop)
            loop = _Loop(plant, controller, experiment)
            return _integrate(loop, method, rtol, atol, jacobian)
        finally:
            controller.free()
    finally:
        plant.free()


def _integrate(loop: _Loop, method: str, rtol: float, atol: float, jacobian: bool) -> Trajectory:
    exp = loop.experiment
    times = communication_points(exp.t_stop, exp.step)
    records: list[tuple[list[float], list[float], list[float], list[float]]] = []
    s0 = loop.initial_state()
    parts = segments(exp.t_stop, exp.breakpoints)
    for k, (t0, t1) in enumerate(parts):
        f = loop.rhs(t1)
        options: dict[str, Any] = {}
        if jacobian:
            options["jac"] = _jacobian(loop, t1)
        sol = solve_ivp(f, (t0, t1), s0, method=method, rtol=rtol, atol=atol, dense_output=True, **options)
        if not sol.success:
            raise RuntimeError(f"the Model Exchange loop failed on [{t0}, {t1}]: {sol.message}")
        last = k == len(parts) - 1
        here = times[(times >= t0) & ((times < t1) | last)]
        for t in here:
            t = float(t)
            records.append(loop.connect(t, sol.sol(t), min(t, float(np.nextafter(t1, -np.inf)))))
        s0 = sol.y[:, -1]
    p_out, c_in, c_out, p_in = (np.array([r[i] for r in records]) for i in range(4))
    signals: dict[str, Array] = {}
    for prefix, names, data in (
        ("plant", loop.p_out_names, p_out),
        ("plant", list(VOLTAGES + DISTURBANCES), p_in),
        ("controller", list(MEASUREMENTS + REFERENCES), c_in),
        ("controller", loop.c_out_names, c_out),
    ):
        for j, name in enumerate(names):
            signals[f"{prefix}.{name}"] = data[:, j].copy()
    return Trajectory(time=times, signals=signals)


def _jacobian(loop: _Loop, segment_end: float) -> Callable[[float, Array], Array]:
    """ds'/ds of the loop by the chain rule over the connections, from each FMU's partial
    derivatives: with y = plant outputs (functions of x_p), V = controller outputs
    (functions of x_c and its inputs y), s' = [f_p(x_p, V); f_c(x_c, y)]."""
    plant, controller = loop.plant, loop.controller
    p_states = plant.state_vrs()
    c_states = controller.state_vrs()
    p_der = plant.derivative_vrs()
    c_der = controller.derivative_vrs()
    y_vrs = plant.vrs(MEASUREMENTS)
    y_in = controller.vrs(MEASUREMENTS)
    v_out = controller.vrs(VOLTAGES)
    v_in = plant.vrs(VOLTAGES)
    before_end = float(np.nextafter(segment_end, -np.inf))

    def jac(t: float, s: Array) -> Array:
        loop.connect(t, s, min(t, before_end))
        dy_dxp = plant.partials(y_vrs, p_states)
        dv_dxc = controller.partials(v_out, c_states)
        dv_dy = controller.partials(v_out, y_in)
        dfp_dxp = plant.partials(p_der, p_states)
        dfp_dv = plant.partials(p_der, v_in)
        dfc_dxc = controller.partials(c_der, c_states)
        dfc_dy = controller.partials(c_der, y_in)
        top = np.hstack((dfp_dxp + dfp_dv @ dv_dy @ dy_dxp, dfp_dv @ dv_dxc))
        bottom = np.hstack((dfc_dy @ dy_dxp, dfc_dxc))
        return np.vstack((top, bottom))

    return jac
