"""heli_closed_loop.ssp and heli_closed_loop_io.ssp in fmpy (``fmpy.ssp.simulation.simulate_ssp``).

fmpy reads the SSD's parameter sets but applies only the one handed to ``simulate_ssp``, with the
names of the variables prefixed by their component (``controller.pitch_ref``). The disturbance is
an fmpy input: a function of time on a system input connector, so it needs
heli_closed_loop_io.ssp (the archive with the system connectors ``d_p``, ``d_y``).

Run: ``PYTHONPATH=python python python/examples/hosts/fmpy_ssp.py dist/heli_closed_loop_io.ssp lqr``
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Callable

from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssv

import ssv


def controller_set(ssp: Path, name: str) -> Any:
    """The parameter set ``resources/<name>.ssv`` of the controller component, as fmpy wants
    it (names prefixed with ``controller.``)."""
    own = read_ssv(str(ssp), resource=f"resources/{name}.ssv")  # validated against the schema
    prefixed = ParameterSet(name=own.name)
    for p in own.parameters:
        prefixed.parameters.append(Parameter(name=f"controller.{p.name}", type=p.type, value=p.value))
    return prefixed


def simulate(ssp: Path, parameter_set: str, disturbance: ssv.Disturbance, t_stop: float, step: float) -> ssv.Run:
    """pitch and yaw (rad) after each communication step, t = h, 2 h, ..., t_stop."""
    inputs: dict[str, Callable[[float], float]] = {}
    if disturbance is not None:
        onset, (d_p, d_y) = disturbance
        inputs = {"d_p": lambda t: d_p if t >= onset else 0.0, "d_y": lambda t: d_y if t >= onset else 0.0}
    rows = simulate_ssp(str(ssp), stop_time=t_stop, step_size=step, parameter_set=controller_set(ssp, parameter_set), input=inputs)
    # row j holds the values after the step from t_j: time t_(j+1); fmpy's float time may run
    # one step past t_stop
    n = round(t_stop / step)
    return {
        "time": [(j + 1) * step for j in range(n)],
        "pitch": [float(v) for v in rows["plant.pitch"][:n]],
        "yaw": [float(v) for v in rows["plant.yaw"][:n]],
    }


if __name__ == "__main__":
    path, controller = Path(sys.argv[1]), sys.argv[2] if len(sys.argv) > 2 else "pi_sfb_pio"
    run = simulate(path, controller, ssv.paper_disturbance(), ssv.stop_time(path), ssv.default_step(path))
    print(f"t = {run['time'][-1]:.3f} s: pitch {run['pitch'][-1]:.7f} rad, yaw {run['yaw'][-1]:.7f} rad")
