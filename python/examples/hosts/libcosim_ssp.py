"""heli_closed_loop.ssp in libcosim (DNV's Open Simulation Platform, ``pip install libcosimpy``).

libcosim applies the parameter set bound in the SSD (``pi_sfb_pio``: the nominal step) and takes
its step (1 ms) from the SSD's DefaultExperiment. Another named controller's set (``lqr``,
``claims``) is applied as initial values, which override the bound ones; the controller is
selected through the Integer ``mode_number`` (libcosim ignores the Enumeration ``mode``). The
disturbance is injected with an override manipulator on the plant inputs ``d_p``, ``d_y``.

Run: ``PYTHONPATH=python python python/examples/hosts/libcosim_ssp.py dist/heli_closed_loop.ssp lqr``
"""

from __future__ import annotations

import sys
from pathlib import Path

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver

import ssv

NANO = 10**9  # libcosim counts time in ns


def simulate(ssp: Path, parameter_set: str | None, disturbance: ssv.Disturbance, t_stop: float, step: float | None = None) -> ssv.Run:
    """pitch and yaw (rad) at every communication point t = 0, h, ..., t_stop; ``parameter_set``
    None keeps the bound set, ``step`` None the SSD's step."""
    log_output_level(CosimLogLevel.ERROR)
    if step is None:
        execution = CosimExecution.from_ssp_file(str(ssp))
        h = ssv.default_step(ssp)
    else:
        execution = CosimExecution.from_ssp_file(str(ssp), step_size=round(step * NANO))
        h = step
    slaves = {s.name.decode(): s.index for s in execution.slave_infos()}
    refs = {
        name: {v.name.decode(): v.reference for v in execution.slave_variables(index)}
        for name, index in slaves.items()
    }
    controller, plant = slaves["controller"], slaves["plant"]
    if parameter_set is not None:
        setters = {
            "Real": execution.real_initial_value,
            "Integer": execution.integer_initial_value,
            "Boolean": execution.boolean_initial_value,
        }
        for name, kind, value in ssv.parameters(ssp, parameter_set):
            assert setters[kind](controller, refs["controller"][name], value), name
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator)
    angles = [refs["plant"]["pitch"], refs["plant"]["yaw"]]
    onset = None if disturbance is None else round(disturbance[0] / h)
    out: ssv.Run = {"time": [], "pitch": [], "yaw": []}
    for k in range(round(t_stop / h) + 1):
        if k > 0:
            assert execution.step(), "libcosim: step failed"
        if disturbance is not None and k == onset:
            # from t = onset on: the override holds until reset
            d = [refs["plant"]["d_p"], refs["plant"]["d_y"]]
            manipulator.slave_real_values(plant, d, list(disturbance[1]))
        pitch, yaw = observer.last_real_values(plant, angles)
        out["time"].append(k * h)
        out["pitch"].append(pitch)
        out["yaw"].append(yaw)
    return out


if __name__ == "__main__":
    path, controller = Path(sys.argv[1]), sys.argv[2] if len(sys.argv) > 2 else None
    run = simulate(path, controller, ssv.paper_disturbance(), ssv.stop_time(path))
    print(f"t = {run['time'][-1]:.3f} s: pitch {run['pitch'][-1]:.7f} rad, yaw {run['yaw'][-1]:.7f} rad")
