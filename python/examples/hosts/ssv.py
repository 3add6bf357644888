"""Read an SSP parameter set (``resources/<name>.ssv``) from an SSP archive, for the host examples.

Each parameter comes back as (name, type, value) with value a float, an int or a bool; the names
are the controller component's variable names. Only the standard library is used, so the
examples for libcosim, Ecos and OMSimulator need nothing else to apply a set.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree import ElementTree

SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"

Value = float | int | bool
#: The disturbance of a run: (onset in s, (d_p, d_y) in V), or None.
Disturbance = tuple[float, tuple[float, float]] | None
#: The result of a run: "time" (s), "pitch", "yaw" (rad) at the communication points.
Run = dict[str, list[float]]


def parameters(ssp: Path, set_name: str) -> list[tuple[str, str, Value]]:
    """The parameters of ``resources/<set_name>.ssv`` in the archive ``ssp``."""
    with zipfile.ZipFile(ssp) as archive:
        root = ElementTree.fromstring(archive.read(f"resources/{set_name}.ssv"))
    out: list[tuple[str, str, Value]] = []
    for p in root.iter(f"{SSV}Parameter"):
        (typed,) = list(p)
        kind = typed.tag.removeprefix(SSV)
        text = typed.get("value", "")
        value: Value
        if kind == "Real":
            value = float(text)
        elif kind == "Integer":
            value = int(text)
        elif kind == "Boolean":
            value = text in ("true", "1")
        else:
            raise ValueError(f"{ssp}: parameter {p.get('name')} has type {kind}")
        out.append((p.get("name", ""), kind, value))
    return out


def default_step(ssp: Path) -> float:
    """The communication step of the SSD's DefaultExperiment (its Open Simulation Platform
    annotation, which libcosim reads)."""
    with zipfile.ZipFile(ssp) as archive:
        root = ElementTree.fromstring(archive.read("SystemStructure.ssd"))
    (algorithm,) = root.iter("{http://opensimulationplatform.com/SSP/OSPAnnotations}FixedStepAlgorithm")
    return float(algorithm.get("baseStepSize", "nan"))


def stop_time(ssp: Path) -> float:
    """The stop time of the SSD's DefaultExperiment."""
    with zipfile.ZipFile(ssp) as archive:
        root = ElementTree.fromstring(archive.read("SystemStructure.ssd"))
    (experiment,) = root.iter("{http://ssp-standard.org/SSP1/SystemStructureDescription}DefaultExperiment")
    return float(experiment.get("stopTime", "nan"))


def paper_disturbance() -> tuple[float, tuple[float, float]]:
    """(onset in s, (d_p, d_y) in V) of the paper's disturbance case, from experiments/cases.toml
    (run the examples from the repository with PYTHONPATH=python)."""
    from heli_cosim.cases import EXPERIMENTS

    d = EXPERIMENTS.case("disturbance").disturbance
    assert d is not None
    return d.onset, d.value


def bound_set(ssp: Path) -> str:
    """The name of the parameter set the SSD binds to the controller (its file's stem)."""
    with zipfile.ZipFile(ssp) as archive:
        root = ElementTree.fromstring(archive.read("SystemStructure.ssd"))
    (binding,) = root.iter("{http://ssp-standard.org/SSP1/SystemStructureDescription}ParameterBinding")
    return Path(binding.get("source", "")).stem
