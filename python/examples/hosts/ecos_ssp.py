"""heli_closed_loop.ssp in Ecos (``pip install ecospy``; needs Debian's ``libtbb12``).

Ecos keeps the SSD's parameter sets by name and applies one when ``init`` is given its name:
``pi_sfb_pio``, the set bound in the SSD (the nominal step). Another named controller's set
(``lqr``, ``claims``) is set variable by variable before ``init``, which is then given no name. The disturbance is set on the plant
inputs ``d_p``, ``d_y`` between two steps, at the onset: ecospy 0.7.2's timed scenario actions
(``add_scenario(real_actions=...)``) never fire in these runs, and its scenario-file loader
passes the wrong string to the library, so a scenario is not usable from Python there.

Run: ``PYTHONPATH=python python python/examples/hosts/ecos_ssp.py dist/heli_closed_loop.ssp``
"""

from __future__ import annotations

import sys
from pathlib import Path

from ecospy.EcosSimulation import EcosSimulation

import ssv


def simulate(ssp: Path, parameter_set: str, disturbance: ssv.Disturbance, t_stop: float, step: float) -> ssv.Run:
    """pitch and yaw (rad) at every communication point t = 0, h, ..., t_stop."""
    out: ssv.Run = {"time": [], "pitch": [], "yaw": []}
    with EcosSimulation(ssp_path=str(ssp), step_size=step) as sim:
        if parameter_set == ssv.bound_set(ssp):
            sim.init(parameter_set=parameter_set)
        else:
            # another set: its values set before init, which then applies no set
            setters = {"Real": sim.set_real, "Integer": sim.set_integer, "Boolean": sim.set_bool}
            for name, kind, value in ssv.parameters(ssp, parameter_set):
                setters[kind](f"controller::{name}", value)
            sim.init()
        onset = None if disturbance is None else round(disturbance[0] / step)
        for k in range(round(t_stop / step) + 1):
            if k > 0:
                sim.step()
            if disturbance is not None and k == onset:
                sim.set_real("plant::d_p", disturbance[1][0])
                sim.set_real("plant::d_y", disturbance[1][1])
            out["time"].append(sim.get_time())
            out["pitch"].append(sim.get_real("plant::pitch"))
            out["yaw"].append(sim.get_real("plant::yaw"))
        sim.terminate()
    return out


if __name__ == "__main__":
    path = Path(sys.argv[1])
    controller = sys.argv[2] if len(sys.argv) > 2 else ssv.bound_set(path)
    run = simulate(path, controller, ssv.paper_disturbance(), ssv.stop_time(path), ssv.default_step(path))
    print(f"t = {run['time'][-1]:.3f} s: pitch {run['pitch'][-1]:.7f} rad, yaw {run['yaw'][-1]:.7f} rad")
