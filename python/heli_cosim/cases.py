"""The project's experiments as ``experiments/cases.toml`` defines them, and their runs in the fmpy
driver.

The file is the one definition of the paper's cases, the plant models they run on (nonlinear,
linear), the named controllers (``pi_sfb_pio``, ``lqr``, ``claims``), ``t_stop``, the
communication ``step`` and the uncertain physical parameters; its comments document every
entry. The Rust models crate reads the same file (``src/cases.rs``). :data:`EXPERIMENTS` holds it,
parsed once when this module is imported, with the committed parameter sets it names
(``experiments/*.json``).

The start values of a run are merged as ``src/experiment.rs`` merges them, so the fmpy driver and
the Rust master configure the FMUs identically (a later entry overrides an earlier one):

- plant (:func:`plant_start_values`): the plant model's ``plant_start``, the case's
  ``plant_start``, then every uncertain parameter at its default (the plant FMU's start value)
  times the case's ``parameter_scale``;
- controller (:func:`controller_start_values`): the plant model's ``controller_start``, the
  controller's ``controller_start``, its parameter set, then the case's ``controller_start``.

Start values are FMU variables by name: a float sets a Real, a bool a Boolean, a str an
Enumeration item by name (``mode = "lqr"``). Variables not named keep the FMU's defaults; the
defaults are the paper's parameters (eq. 9) and gains, the LQR gain included. Units: angles in
rad, voltages in V, times in s.
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, TypeVar

from heli_cosim import metrics
from heli_cosim.cosim import Experiment, FmuUnit, Signal, Trajectory, load_fmu, simulate

#: ``<root>/experiments`` (this file is ``<root>/python/heli_cosim/cases.py``).
EXPERIMENTS_DIR = Path(__file__).resolve().parents[2] / "experiments"
CASES_TOML = EXPERIMENTS_DIR / "cases.toml"

StartValue = float | bool | str
"""A start value as the file gives it: Real (float), Boolean (bool), Enumeration item (str)."""

StartValues = Mapping[str, StartValue]
"""Start values by FMU variable name."""


@dataclass(frozen=True)
class Disturbance:
    """An input disturbance: ``value`` (V, added to [V_p, V_y]) for t >= ``onset`` (s)."""

    value: tuple[float, float]
    onset: float

    def at(self, t: float) -> tuple[float, float]:
        """d(t): the value from the onset on, 0 before."""
        return self.value if t >= self.onset else (0.0, 0.0)


@dataclass(frozen=True)
class Plant:
    """A plant model the cases run on: the plant FMU's ``linear`` switch, and what the controller
    does about gravity there."""

    name: str
    title: str
    plant_start: StartValues = field(hash=False)
    controller_start: StartValues = field(hash=False)


@dataclass(frozen=True)
class ParameterSet:
    """A committed parameter set: controller start values by name, from ``experiments/<file>``."""

    file: str
    controller_start: Mapping[str, float] = field(hash=False)


@dataclass(frozen=True)
class Controller:
    """A controller of the comparisons: a mode of the controller FMU with its parameters."""

    name: str
    title: str
    controller_start: StartValues = field(hash=False)
    parameter_set: ParameterSet | None

    def start_values(self) -> dict[str, StartValue]:
        """The controller's start values: its own, then its parameter set's."""
        start = dict(self.controller_start)
        if self.parameter_set is not None:
            start.update(self.parameter_set.controller_start)
        return start


@dataclass(frozen=True)
class Case:
    """One of the paper's runs (and one beyond the paper)."""

    key: str
    """A short name for files and command lines."""
    title: str
    reference: tuple[float, float]
    """The step reference [pitch, yaw] (rad) from t = 0."""
    disturbance: Disturbance | None
    parameter_scale: float
    """Factor on the uncertain physical plant parameters; the controller keeps its nominal model."""
    plants: tuple[str, ...] | None
    """The plant models this case runs on (every plant when None)."""
    plant_start: StartValues = field(hash=False)
    controller_start: StartValues = field(hash=False)

    def window(self, t_end: float) -> tuple[float, float] | None:
        """The window [onset, t_end] of the disturbance-rejection metrics, or None."""
        return None if self.disturbance is None else (self.disturbance.onset, t_end)

    def disturbance_at(self, t: float) -> tuple[float, float]:
        """d(t) of this case (V)."""
        return (0.0, 0.0) if self.disturbance is None else self.disturbance.at(t)

    def runs_on(self, plant: str) -> bool:
        return self.plants is None or plant in self.plants


@dataclass(frozen=True)
class Experiments:
    """Everything in ``experiments/cases.toml``."""

    t_stop: float
    """Length of every run (s)."""
    step: float
    """Communication step of every co-simulation (s)."""
    uncertain_parameters: tuple[str, ...]
    """The physical plant parameters the uncertainty cases scale (every one but g)."""
    plants: tuple[Plant, ...]
    controllers: tuple[Controller, ...]
    cases: tuple[Case, ...]

    @property
    def plant_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.plants)

    @property
    def controller_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.controllers)

    @property
    def case_keys(self) -> tuple[str, ...]:
        return tuple(c.key for c in self.cases)

    def plant(self, name: str) -> Plant:
        return _find(self.plants, [p.name for p in self.plants], name, "plant")

    def controller(self, name: str) -> Controller:
        return _find(self.controllers, [c.name for c in self.controllers], name, "controller")

    def case(self, key: str) -> Case:
        return _find(self.cases, [c.key for c in self.cases], key, "case")


_Item = TypeVar("_Item")


def _find(items: tuple[_Item, ...], names: list[str], name: str, what: str) -> _Item:
    if name not in names:
        raise KeyError(f"unknown {what} {name!r} (known: {', '.join(names)})")
    return items[names.index(name)]


_STARTS = frozenset({"plant_start", "controller_start"})


def _table(data: Any, where: str, required: set[str], optional: frozenset[str] = frozenset()) -> dict[str, Any]:
    """``data`` as a table with every ``required`` key and no keys but those and ``optional``."""
    if not isinstance(data, dict):
        raise ValueError(f"{where}: not a table")
    missing = required - data.keys()
    unknown = data.keys() - required - optional
    if missing or unknown:
        raise ValueError(f"{where}: missing {sorted(missing)}, unknown {sorted(unknown)}")
    return data


def _number(x: Any, where: str) -> float:
    if isinstance(x, bool) or not isinstance(x, int | float):
        raise ValueError(f"{where}: {x!r} is not a number")
    return float(x)


def _pair(x: Any, where: str) -> tuple[float, float]:
    if not isinstance(x, list) or len(x) != 2:
        raise ValueError(f"{where}: {x!r} is not a pair of numbers")
    return (_number(x[0], where), _number(x[1], where))


def _names(x: Any, where: str) -> tuple[str, ...]:
    if not isinstance(x, list) or not all(isinstance(n, str) for n in x):
        raise ValueError(f"{where}: {x!r} is not a list of names")
    return tuple(x)


def _start_values(data: Any, where: str) -> StartValues:
    """A table of start values: a bool is a Boolean, a number a Real, a string an item name."""
    if not isinstance(data, dict):
        raise ValueError(f"{where}: not a table")
    values: dict[str, StartValue] = {}
    for name, value in data.items():
        values[name] = value if isinstance(value, bool | str) else _number(value, f"{where}: {name}")
    return MappingProxyType(values)


def _parameter_set(file: str, directory: Path) -> ParameterSet:
    """The committed parameter set ``directory/file``: its ``controller_start``, every value a
    finite number (the file's other entries record how it was made and are not read)."""
    path = directory / file
    data = json.loads(path.read_text(encoding="utf-8"))
    values = data.get("controller_start") if isinstance(data, dict) else None
    if not isinstance(values, dict):
        raise ValueError(f"{path}: no controller_start object")
    start = {str(k): _number(v, f"{path}: {k}") for k, v in values.items()}
    not_finite = [k for k, v in start.items() if not math.isfinite(v)]
    if not_finite:
        raise ValueError(f"{path}: {not_finite[0]} is not finite")
    return ParameterSet(file, MappingProxyType(start))


def _plant(data: Any) -> Plant:
    p = _table(data, "[[plants]]", {"name", "title"}, _STARTS)
    where = f"plant {p['name']}"
    return Plant(
        name=p["name"],
        title=p["title"],
        plant_start=_start_values(p.get("plant_start", {}), where),
        controller_start=_start_values(p.get("controller_start", {}), where),
    )


def _controller(data: Any, directory: Path) -> Controller:
    c = _table(data, "[[controllers]]", {"name", "title"}, frozenset({"controller_start", "parameter_set"}))
    return Controller(
        name=c["name"],
        title=c["title"],
        controller_start=_start_values(c.get("controller_start", {}), f"controller {c['name']}"),
        parameter_set=_parameter_set(c["parameter_set"], directory) if "parameter_set" in c else None,
    )


def _case(data: Any, plant_names: tuple[str, ...]) -> Case:
    c = _table(data, "[[cases]]", {"key", "title", "reference"},
               _STARTS | {"disturbance", "parameter_scale", "plants"})  # fmt: skip
    where = f"case {c['key']}"
    disturbance = None
    if "disturbance" in c:
        d = _table(c["disturbance"], f"{where}: disturbance", {"value", "onset"})
        disturbance = Disturbance(_pair(d["value"], where), _number(d["onset"], where))
    plants = _names(c["plants"], where) if "plants" in c else None
    for plant in plants or ():
        if plant not in plant_names:
            raise ValueError(f"{where} names an unknown plant {plant}")
    return Case(
        key=c["key"],
        title=c["title"],
        reference=_pair(c["reference"], where),
        disturbance=disturbance,
        parameter_scale=_number(c.get("parameter_scale", 1.0), where),
        plants=plants,
        plant_start=_start_values(c.get("plant_start", {}), where),
        controller_start=_start_values(c.get("controller_start", {}), where),
    )


def load(path: Path = CASES_TOML) -> Experiments:
    """Parse and check an experiments file (ValueError for a malformed one); the parameter sets
    it names are read from its directory."""
    with path.open("rb") as f:
        data = _table(
            tomllib.load(f),
            path.name,
            {"t_stop", "step", "uncertain_parameters", "plants", "controllers", "cases"},
        )
    plants = tuple(_plant(p) for p in data["plants"])
    return Experiments(
        t_stop=_number(data["t_stop"], "t_stop"),
        step=_number(data["step"], "step"),
        uncertain_parameters=_names(data["uncertain_parameters"], "uncertain_parameters"),
        plants=plants,
        controllers=tuple(_controller(c, path.parent) for c in data["controllers"]),
        cases=tuple(_case(c, tuple(p.name for p in plants)) for c in data["cases"]),
    )


EXPERIMENTS = load()
"""The experiments of ``experiments/cases.toml``."""


def nominal_parameters(plant_unit: FmuUnit) -> dict[str, float]:
    """The uncertain parameters at the plant FMU's defaults (its model description's start
    values), by name."""
    return {name: float(plant_unit.default(name)) for name in EXPERIMENTS.uncertain_parameters}


def plant_start_values(case: Case, plant: Plant, nominal: Mapping[str, float]) -> dict[str, StartValue]:
    """The plant's start values of ``case`` on ``plant``: the plant model's, the case's, then the
    physical parameters ``nominal`` (by name; :func:`nominal_parameters`) scaled by the case."""
    start = {**plant.plant_start, **case.plant_start}
    for name, value in nominal.items():
        start[name] = value * case.parameter_scale
    return start


def controller_start_values(case: Case, plant: Plant, controller: Controller) -> dict[str, StartValue]:
    """The controller's start values of ``case`` on ``plant``: the plant model's, the
    controller's (its parameter set included), then the case's."""
    return {**plant.controller_start, **controller.start_values(), **case.controller_start}


def constant_signal(value: tuple[float, float]) -> Signal:
    """The signal that is ``value`` at every t >= 0 (a step at t = 0)."""

    def signal(t: float) -> tuple[float, float]:
        return value

    return signal


def experiment(
    plant_unit: FmuUnit,
    case: Case,
    plant_kind: str,
    controller_kind: str,
    step: float = EXPERIMENTS.step,
    t_stop: float = EXPERIMENTS.t_stop,
) -> Experiment:
    """The :class:`~heli_cosim.cosim.Experiment` of ``case`` on the plant model ``plant_kind``
    with the controller ``controller_kind`` (ValueError if the case does not run on that plant)."""
    if not case.runs_on(plant_kind):
        raise ValueError(f"case {case.key} does not run on the {plant_kind} plant")
    plant = EXPERIMENTS.plant(plant_kind)
    return Experiment(
        plant_start=plant_start_values(case, plant, nominal_parameters(plant_unit)),
        controller_start=controller_start_values(case, plant, EXPERIMENTS.controller(controller_kind)),
        reference=constant_signal(case.reference),
        disturbance=case.disturbance_at,
        breakpoints=() if case.disturbance is None else (case.disturbance.onset,),
        t_stop=t_stop,
        step=step,
    )


@dataclass(frozen=True)
class RunMetrics:
    """The metrics of one run: per axis, and the peak |V| of each motor voltage (V)."""

    pitch: metrics.AxisMetrics
    yaw: metrics.AxisMetrics
    peak_V_p: float
    peak_V_y: float


@dataclass(frozen=True)
class Run:
    """One co-simulated run and its metrics."""

    case: Case
    plant_kind: str
    controller_kind: str
    trajectory: Trajectory
    metrics: RunMetrics


def run_metrics(trajectory: Trajectory, case: Case) -> RunMetrics:
    """Metrics of a recorded run against the case's reference r, with the disturbance window
    [onset, last recorded time] if the case has a disturbance.

    The peak controller output is max |V| of the controller's ``V_p``/``V_y`` outputs (the motor
    voltages it commands, gravity feed-forward included; the disturbance is not part of it).
    """
    t = trajectory.time
    window = case.window(float(t[-1]))
    return RunMetrics(
        pitch=metrics.axis_metrics(t, trajectory["plant.pitch"], case.reference[0], window),
        yaw=metrics.axis_metrics(t, trajectory["plant.yaw"], case.reference[1], window),
        peak_V_p=metrics.max_abs(trajectory["controller.V_p"]),
        peak_V_y=metrics.max_abs(trajectory["controller.V_y"]),
    )


def run_case(
    plant_fmu: Path,
    controller_fmu: Path,
    case: Case,
    plant_kind: str,
    controller_kind: str,
    step: float = EXPERIMENTS.step,
    t_stop: float = EXPERIMENTS.t_stop,
) -> Run:
    """Co-simulate one run (Gauss-Seidel master) and compute its metrics."""
    exp = experiment(load_fmu(plant_fmu), case, plant_kind, controller_kind, step, t_stop)
    trajectory = simulate(plant_fmu, controller_fmu, exp)
    return Run(case, plant_kind, controller_kind, trajectory, run_metrics(trajectory, case))


def run_all(
    plant_fmu: Path,
    controller_fmu: Path,
    cases: tuple[Case, ...] = EXPERIMENTS.cases,
    plants: tuple[str, ...] = EXPERIMENTS.plant_names,
    controllers: tuple[str, ...] = EXPERIMENTS.controller_names,
    step: float = EXPERIMENTS.step,
) -> list[Run]:
    """Every combination, in the order plant, case, controller (each case on the plants it runs
    on)."""
    return [
        run_case(plant_fmu, controller_fmu, case, plant, controller, step)
        for plant in plants
        for case in cases
        if case.runs_on(plant)
        for controller in controllers
    ]
