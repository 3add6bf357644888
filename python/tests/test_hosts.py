"""The SSPs in the co-simulation engines people use: fmpy, libcosim (libcosimpy), Ecos (ecospy)
and OMSimulator, each driven by the example of python/examples/hosts/ that docs/hosts.md shows.

Oracle: fmpy's SSP master, an independent importer. The engines' fixed-step masters differ from
fmpy's in when a value crosses a connection: fmpy starts every connection at 0 and moves values
after each step (a plant input set at t reaches the plant one step late), libcosim and Ecos pass
the initial outputs before the first step and the disturbance at its onset. A delay of one step
h in a loop whose solution is smooth perturbs the trajectory by O(h), so each engine is checked
to be first-order close to fmpy: the largest difference e(h) over the run shrinks by a factor
2 +- 0.3 from h = 1 ms to h/2 (the O(h) term dominates), and the Richardson extrapolation
2 e(h/2) - e(h) cancels at least 95 % of it (what is left is the O(h^2) term: with the
observer's fast poles, about 1 % of e(h) at 1 ms).
"""

from __future__ import annotations

import functools
import importlib
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

from heli_cosim.cases import EXPERIMENTS

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "hosts"
H = EXPERIMENTS.step
T_STOP = EXPERIMENTS.t_stop
Run = dict[str, list[float]]


def example(name: str) -> ModuleType:
    """A module of python/examples/hosts (they import each other by plain name)."""
    if str(EXAMPLES) not in sys.path:
        sys.path.insert(0, str(EXAMPLES))
    return importlib.import_module(name)


def ssp_file(dist_dir: Path, name: str) -> Path:
    path = dist_dir / name
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo xtask dist` first", pytrace=False)
    return path


def disturbance(case_key: str) -> tuple[float, tuple[float, float]] | None:
    d = EXPERIMENTS.case(case_key).disturbance
    return None if d is None else (d.onset, d.value)


@functools.cache
def fmpy_run(dist_dir: Path, controller: str, case_key: str, step: float) -> Run:
    # the disturbance needs the system inputs of the _io archive
    name = "heli_closed_loop_io.ssp" if disturbance(case_key) else "heli_closed_loop.ssp"
    run: Run = example("fmpy_ssp").simulate(ssp_file(dist_dir, name), controller, disturbance(case_key), T_STOP, step)
    return run


def engine_run(engine: str, ssp: Path, controller: str, case_key: str, step: float) -> Run:
    module = example(f"{engine}_ssp")
    run: Run = module.simulate(ssp, controller, disturbance(case_key), T_STOP, step)
    return run


def on_grid(run: Run, step: float) -> Any:
    """pitch, yaw at t = k H, k = 1 .. T_STOP / H, from a run at ``step`` (H / step an integer)."""
    stride = round(H / step)
    times = np.asarray(run["time"])
    k = np.arange(1, round(T_STOP / H) + 1)
    rows = np.searchsorted(times, k * stride * step - step / 4)
    assert np.allclose(times[rows], k * H, atol=step / 4)
    return np.column_stack((np.asarray(run["pitch"])[rows], np.asarray(run["yaw"])[rows]))


def compare_first_order(name: str, engine: dict[float, Run], reference: dict[float, Run]) -> None:
    e = {h: on_grid(engine[h], h) - on_grid(reference[h], h) for h in engine}
    e_h, e_h2 = (float(np.max(np.abs(e[h]))) for h in (H, H / 2))
    limit = float(np.max(np.abs(2 * e[H / 2] - e[H])))
    print(f"{name}: max |engine - fmpy| {e_h:.3e} rad at h, {e_h2:.3e} at h/2 (ratio {e_h / e_h2:.3f}); extrapolated {limit:.2e} rad")
    assert 1.7 < e_h / e_h2 < 2.3, (e_h, e_h2)
    assert limit < 0.05 * e_h, (limit, e_h)


@pytest.mark.parametrize("case_key", ["nominal", "disturbance"])
@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
def test_engine_runs_the_ssp_like_fmpy(dist_dir: Path, engine: str, case_key: str) -> None:
    """The SSP unchanged, its bound parameter set (pi_sfb_pio: the nominal step), the
    disturbance injected the engine's way."""
    ssp = ssp_file(dist_dir, "heli_closed_loop.ssp")
    runs = {h: engine_run(engine, ssp, "pi_sfb_pio", case_key, h) for h in (H, H / 2)}
    reference = {h: fmpy_run(dist_dir, "pi_sfb_pio", case_key, h) for h in (H, H / 2)}
    compare_first_order(f"{engine} {case_key}", runs, reference)


def test_libcosim_takes_the_ssds_step_and_bound_set(dist_dir: Path) -> None:
    """With no step and no set named, libcosim runs the SSD's DefaultExperiment step with the
    bound set: the same run as with both given."""
    ssp = ssp_file(dist_dir, "heli_closed_loop.ssp")
    lc = example("libcosim_ssp")
    default: Run = lc.simulate(ssp, None, None, T_STOP)
    explicit: Run = lc.simulate(ssp, "pi_sfb_pio", None, T_STOP, H)
    assert default == explicit
    assert abs(default["pitch"][-1] - 1.0) < 1e-3 and abs(default["yaw"][-1] - 1.0) < 1e-3


@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
def test_engine_runs_the_lqr_baseline_like_fmpy(dist_dir: Path, engine: str) -> None:
    """A libcosim (or Ecos) user selects the LQR baseline with the SSP's parameter set `lqr` (its
    mode_number = 2: libcosim ignores the Enumeration `mode`); the run is fmpy's LQR run to
    first order, and not the default controller's."""
    ssp = ssp_file(dist_dir, "heli_closed_loop.ssp")
    runs = {h: engine_run(engine, ssp, "lqr", "nominal", h) for h in (H, H / 2)}
    reference = {h: fmpy_run(dist_dir, "lqr", "nominal", h) for h in (H, H / 2)}
    compare_first_order(f"{engine} lqr", runs, reference)
    default = fmpy_run(dist_dir, "pi_sfb_pio", "nominal", H)
    assert float(np.max(np.abs(on_grid(runs[H], H) - on_grid(default, H)))) > 1e-2


def test_omsimulator_example(dist_dir: Path) -> None:
    """OMSimulator is not on PyPI for this platform; where its Python package is installed,
    the example runs and agrees with fmpy to first order."""
    pytest.importorskip("OMSimulator")
    ssp = ssp_file(dist_dir, "heli_closed_loop.ssp")
    for case_key in ("nominal", "disturbance"):
        runs = {h: engine_run("omsimulator", ssp, "pi_sfb_pio", case_key, h) for h in (H, H / 2)}
        reference = {h: fmpy_run(dist_dir, "pi_sfb_pio", case_key, h) for h in (H, H / 2)}
        compare_first_order(f"omsimulator {case_key}", runs, reference)


def test_the_snippets_of_docs_hosts_are_excerpts_of_the_examples(project_root: Path) -> None:
    """docs/hosts.md shows the examples that the tests above run: each ```python block names its
    file on its first line and is a contiguous run of that file's lines (up to indentation)."""
    import re
    import textwrap

    text = (project_root / "docs" / "hosts.md").read_text()
    blocks = re.findall(r"```python\n# (\S+)\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 6
    for file, body in blocks:
        lines = (project_root / file).read_text().split("\n")
        wanted = textwrap.dedent(body).rstrip("\n")
        n = wanted.count("\n") + 1
        found = any(textwrap.dedent("\n".join(lines[i : i + n])) == wanted for i in range(len(lines)))
        assert found, f"docs/hosts.md: a snippet is not in {file}:\n{wanted}"
