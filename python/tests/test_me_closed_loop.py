"""The closed loop of the two FMUs as Model Exchange (:mod:`heli_cosim.me_loop`: one adaptive
solver integrates both FMUs' derivatives through their C interfaces).

Oracle: the independent monolithic scipy simulation of :mod:`heli_cosim.closed_loop_oracle`.
Without a zero-order hold there is no O(h) error to extrapolate away: the Model Exchange loop
meets the oracle to the solvers' tolerance (measured over 10 s: at most 6.4e-10 rad on the nonlinear
plant, 4.2e-9 rad on the linear one).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from heli_cosim import cases
from heli_cosim.cases import EXPERIMENTS
from heli_cosim.closed_loop_oracle import LOOPS, Loop, paper_gains, reference
from heli_cosim.cosim import Experiment, Slave, Trajectory, load_fmu, simulate
from heli_cosim.me_loop import _jacobian, _Loop, simulate_me

Array = NDArray[np.float64]

#: The paper's runs last 10 s; samples every 10 ms are compared.
T_STOP = 10.0
SAMPLE = 1e-2


def experiment(plant_fmu: Path, loop: Loop, step: float = SAMPLE, t_stop: float = T_STOP) -> Experiment:
    case = EXPERIMENTS.case(loop.case_key)
    return cases.experiment(load_fmu(plant_fmu), case, loop.plant_kind, loop.controller_kind, step, t_stop)


def angles(tr: Trajectory) -> Array:
    return np.column_stack((tr["plant.pitch"], tr["plant.yaw"]))


@pytest.mark.parametrize("loop", LOOPS, ids=lambda lp: f"{lp.plant_kind}-{lp.case_key}-{lp.controller_kind}")
def test_model_exchange_loop_meets_the_monolithic_oracle(
    plant_fmu: Path, controller_fmu: Path, loop: Loop
) -> None:
    tr = simulate_me(plant_fmu, controller_fmu, experiment(plant_fmu, loop))
    assert tr.time[-1] == pytest.approx(T_STOP)
    deviation = float(np.max(np.abs(angles(tr) - reference(loop, paper_gains(), tr.time))))
    print(f"{loop.plant_kind}/{loop.case_key}/{loop.controller_kind}: max |ME - oracle| = {deviation:.2e} rad")
    assert deviation < 1e-7


def test_an_implicit_solver_with_the_fmus_jacobian_meets_the_oracle(plant_fmu: Path, controller_fmu: Path) -> None:
    # Radau gets ds'/ds assembled from fmi2GetDirectionalDerivative of both FMUs (chain rule
    # over the connections); a wrong partial derivative would slow it down or mislead it.
    loop = next(lp for lp in LOOPS if lp.case_key == "disturbance" and lp.plant_kind == "nonlinear")
    tr = simulate_me(plant_fmu, controller_fmu, experiment(plant_fmu, loop), method="Radau", jacobian=True)
    deviation = float(np.max(np.abs(angles(tr) - reference(loop, paper_gains(), tr.time))))
    assert deviation < 1e-7


@pytest.mark.parametrize("controller_kind", ["paper", "lqr"])
def test_the_loop_jacobian_matches_central_differences(
    plant_fmu: Path, controller_fmu: Path, controller_kind: str
) -> None:
    loop = next(lp for lp in LOOPS if lp.case_key == "disturbance" and lp.controller_kind == controller_kind)
    exp = experiment(plant_fmu, loop)
    plant = Slave(load_fmu(plant_fmu), "plant", "ModelExchange")
    controller = Slave(load_fmu(controller_fmu), "controller", "ModelExchange")
    try:
        plant.initialize(exp.plant_start, 0.0, exp.t_stop)
        controller.initialize(exp.controller_start, 0.0, exp.t_stop)
        me = _Loop(plant, controller, exp)
        rng = np.random.default_rng(3)
        s = rng.uniform(-0.5, 0.5, me.n_plant + me.n_controller)
        f = me.rhs(T_STOP)
        jac = _jacobian(me, T_STOP)(4.0, s)
        h = 1e-6
        fd = np.column_stack(
            [(f(4.0, s + h * e) - f(4.0, s - h * e)) / (2 * h) for e in np.eye(len(s))]
        )
        np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(jac)))
    finally:
        controller.free()
        plant.free()


def test_with_the_output_limits_co_simulation_approaches_model_exchange(
    plant_fmu: Path, controller_fmu: Path
) -> None:
    # The case with the amplifier limits, where the controller's limited axes are decided per
    # communication step in Co-Simulation and continuously in Model Exchange: the co-simulated
    # loop approaches the Model Exchange loop at first order in h (zero-order hold and the
    # switching of the limit together). Measured over 3 s, max |CS - ME| in rad.
    loop = Loop("hardware_step_saturated", "nonlinear", "paper", 1.0, False)
    t_stop = 3.0
    steps = [4e-3, 2e-3, 1e-3]
    me = simulate_me(plant_fmu, controller_fmu, experiment(plant_fmu, loop, steps[-1], t_stop))
    v_p_max = float(load_fmu(controller_fmu).default("V_p_max"))
    assert np.max(np.abs(me["controller.V_p"])) == pytest.approx(v_p_max), "the limit is reached"
    deviations = []
    for h in steps:
        cs = simulate(plant_fmu, controller_fmu, experiment(plant_fmu, loop, h, t_stop))
        stride = round(h / steps[-1])
        deviations.append(float(np.max(np.abs(angles(cs) - angles(me)[::stride]))))
    print("h = " + ", ".join(f"{h:g}: {d:.3e} rad" for h, d in zip(steps, deviations)))
    for coarse, fine in zip(deviations, deviations[1:]):
        assert coarse / fine == pytest.approx(2.0, abs=0.3)
