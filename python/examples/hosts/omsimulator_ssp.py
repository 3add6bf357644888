"""heli_closed_loop.ssp in OMSimulator (its Python package, ``OMSimulator``; not on PyPI for
Linux x86-64 with Python 3.11: it comes with OpenModelica or a build from its sources).

OMSimulator applies the parameter set bound in the SSD (``pi_sfb_pio``: the nominal step) and
the step of its fixed-step master annotation (1 ms). Another named controller's set is applied
with ``setReal``/``setInteger``/``setBoolean`` after ``instantiate``. The disturbance is set on the
plant inputs ``d_p``, ``d_y`` between ``stepUntil`` calls.

Run: ``PYTHONPATH=python python python/examples/hosts/omsimulator_ssp.py dist/heli_closed_loop.ssp``
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from OMSimulator import OMSimulator

import ssv


def simulate(ssp: Path, parameter_set: str | None, disturbance: ssv.Disturbance, t_stop: float, step: float) -> ssv.Run:
    """pitch and yaw (rad) at every communication point t = 0, h, ..., t_stop."""
    oms = OMSimulator()
    oms.setTempDirectory(tempfile.mkdtemp())
    model, status = oms.importFile(str(ssp))
    root = f"{model}.{model}"  # the model and its root system are both named heli_closed_loop
    oms.setResultFile(model, "")
    oms.setFixedStepSize(root, step)
    oms.setStopTime(model, t_stop)
    oms.instantiate(model)
    if parameter_set is not None:
        setters = {"Real": oms.setReal, "Integer": oms.setInteger, "Boolean": oms.setBoolean}
        for name, kind, value in ssv.parameters(ssp, parameter_set):
            setters[kind](f"{root}.controller.{name}", value)
    oms.initialize(model)
    out: ssv.Run = {"time": [], "pitch": [], "yaw": []}
    onset = None if disturbance is None else round(disturbance[0] / step)
    for k in range(round(t_stop / step) + 1):
        if k > 0:
            oms.stepUntil(model, k * step)
        if disturbance is not None and k == onset:
            oms.setReal(f"{root}.plant.d_p", disturbance[1][0])
            oms.setReal(f"{root}.plant.d_y", disturbance[1][1])
        out["time"].append(k * step)
        out["pitch"].append(oms.getReal(f"{root}.plant.pitch")[0])
        out["yaw"].append(oms.getReal(f"{root}.plant.yaw")[0])
    oms.terminate(model)
    oms.delete(model)
    return out


if __name__ == "__main__":
    path, controller = Path(sys.argv[1]), sys.argv[2] if len(sys.argv) > 2 else None
    run = simulate(path, controller, ssv.paper_disturbance(), ssv.stop_time(path), ssv.default_step(path))
    print(f"t = {run['time'][-1]:.3f} s: pitch {run['pitch'][-1]:.7f} rad, yaw {run['yaw'][-1]:.7f} rad")
