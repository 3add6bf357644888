"""dist/heli_closed_loop.ssp and dist/heli_closed_loop_io.ssp (written by `cargo xtask dist`):
structure, parameter sets, and fmpy runs them. The other engines: test_hosts.py.

Oracles: the SSP 1.0 XML schemas (fmpy ships them and validates every SSD and SSV it reads); the
FMUs in dist/ (the archives must embed exactly them); experiments/cases.toml read by heli_cosim
(the parameter sets must say what it says); OMSimulator 3.0's SSD reader, whose rules are cited
where they are checked; fmpy's own SSP master (``simulate_ssp``, a Jacobi scheme), compared with
heli_cosim's Jacobi master step by step, and, in the limit h -> 0 (Richardson extrapolation), with
heli_cosim's Gauss-Seidel co-simulation of the same case.
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from xml.etree import ElementTree
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd, read_ssv

from heli_cosim import cases
from heli_cosim.cases import EXPERIMENTS, Disturbance
from heli_cosim.cosim import Experiment, load_fmu, simulate

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
NS["osp"] = "http://opensimulationplatform.com/SSP/OSPAnnotations"
MEASUREMENTS = ("pitch", "yaw", "pitch_rate", "yaw_rate")
#: The archives: the portable one (connections between components only) and the one with the
#: system's own inputs and outputs.
VARIANTS = ("heli_closed_loop.ssp", "heli_closed_loop_io.ssp")


def archive(dist_dir: Path, name: str) -> Path:
    path = dist_dir / name
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo xtask dist` first", pytrace=False)
    return path


@pytest.fixture(scope="module")
def ssp(dist_dir: Path) -> Path:
    return archive(dist_dir, VARIANTS[0])


@pytest.fixture(scope="module")
def ssp_io(dist_dir: Path) -> Path:
    return archive(dist_dir, VARIANTS[1])


def ssd_root(path: Path) -> Any:
    with zipfile.ZipFile(path) as zf:
        return ElementTree.fromstring(zf.read("SystemStructure.ssd"))


@pytest.mark.parametrize("variant", VARIANTS)
def test_archive_embeds_the_fmus_of_dist_and_a_set_per_controller(
    dist_dir: Path, variant: str, plant_fmu: Path, controller_fmu: Path
) -> None:
    with zipfile.ZipFile(archive(dist_dir, variant)) as zf:
        names = set(zf.namelist())
        sets = {f"resources/{c}.ssv" for c in EXPERIMENTS.controller_names}
        assert names == {"SystemStructure.ssd", "resources/heli_plant.fmu", "resources/heli_controller.fmu"} | sets
        assert zf.read("resources/heli_plant.fmu") == plant_fmu.read_bytes()
        assert zf.read("resources/heli_controller.fmu") == controller_fmu.read_bytes()


@pytest.mark.parametrize("variant", VARIANTS)
def test_ssd_is_valid_and_connects_the_loop(dist_dir: Path, variant: str) -> None:
    path = archive(dist_dir, variant)
    ssd = read_ssd(str(path), validate=True)  # raises if the SSD (or a bound SSV) violates the schema
    assert ssd.version == "1.0"
    system = ssd.system
    components = {c.name: c for c in system.elements}
    assert {n: c.source for n, c in components.items()} == {
        "plant": "resources/heli_plant.fmu",
        "controller": "resources/heli_controller.fmu",
    }
    links: set[tuple[str | None, str, str | None, str]] = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in system.connections}
    expected: set[tuple[str | None, str, str | None, str]] = {("plant", m, "controller", m) for m in MEASUREMENTS}
    expected |= {("controller", v, "plant", v) for v in ("V_p", "V_y")}
    if variant.endswith("_io.ssp"):
        expected |= {(None, d, "plant", d) for d in ("d_p", "d_y")}
        expected |= {("plant", y, None, y) for y in ("pitch", "yaw")}
        expected |= {("controller", v, None, v) for v in ("V_p", "V_y")}
        assert {(c.name, c.kind) for c in system.connectors} == {
            ("d_p", "input"), ("d_y", "input"), ("pitch", "output"), ("yaw", "output"), ("V_p", "output"), ("V_y", "output")
        }
    else:
        # libcosim and Ecos refuse a connection without startElement or endElement
        assert system.connectors == []
    assert links == expected
    for name, component in components.items():
        unit = load_fmu(dist_dir / Path(component.source).name)
        for connector in component.connectors:
            # every connector of a component is a variable of its FMU with the same causality
            assert unit.variables[connector.name].causality == connector.kind, (name, connector.name)
            # every input is connected (fmpy wires an unconnected one to a stale source)
            if connector.kind == "input":
                assert any(c.endElement == name and c.endConnector == connector.name for c in system.connections), connector.name
    # one binding, on the controller: the set of the first named controller (the nominal step)
    assert system.parameterBindings == [] and components["plant"].parameterBindings == []
    (binding,) = components["controller"].parameterBindings
    assert binding.source == f"resources/{EXPERIMENTS.controller_names[0]}.ssv"
    (bound,) = binding.parameterValues
    assert bound.name == EXPERIMENTS.controller_names[0]


@pytest.mark.parametrize("controller", EXPERIMENTS.controller_names)
def test_parameter_sets_are_the_named_controllers_of_cases_toml(ssp: Path, controller_fmu: Path, controller: str) -> None:
    """Each set: the nominal case's references, then the controller's start values; an
    Enumeration item as the value of the item on `<name>_number` (libcosim cannot set
    Enumerations and refuses ssv:Enumeration)."""
    own = read_ssv(str(ssp), resource=f"resources/{controller}.ssv")  # schema-validated
    assert own.name == controller
    got = {p.name: (p.type, p.value) for p in own.parameters}
    assert len(got) == len(own.parameters)
    unit = load_fmu(controller_fmu)
    reference = EXPERIMENTS.case("nominal").reference
    expected: dict[str, tuple[str, str]] = {"pitch_ref": ("Real", repr(reference[0])), "yaw_ref": ("Real", repr(reference[1]))}
    for name, value in EXPERIMENTS.controller(controller).start_values().items():
        if isinstance(value, bool):
            expected[name] = ("Boolean", "true" if value else "false")
        elif isinstance(value, str):
            expected[f"{name}_number"] = ("Integer", str(unit.item_value(name, value)))
        else:
            expected[name] = ("Real", repr(float(value)))
    assert got == expected
    for name, (kind, _) in got.items():
        variable = unit.variables[name]
        assert variable.type == kind and variable.causality in ("parameter", "input"), name


def test_the_parameter_sets_are_in_dist_as_loose_files(dist_dir: Path, ssp: Path) -> None:
    """dist/parameter_sets/<controller>.ssv: one per named controller, byte-identical to the
    SSP's resource, schema-valid as a file of its own (fmpy's read_ssv validates it)."""
    folder = dist_dir / "parameter_sets"
    assert sorted(p.name for p in folder.glob("*.ssv")) == sorted(f"{c}.ssv" for c in EXPERIMENTS.controller_names)
    with zipfile.ZipFile(ssp) as zf:
        for controller in EXPERIMENTS.controller_names:
            loose = folder / f"{controller}.ssv"
            assert loose.read_bytes() == zf.read(f"resources/{controller}.ssv"), controller
            assert read_ssv(str(loose)).name == controller


@pytest.mark.parametrize("variant", VARIANTS)
def test_default_experiment_and_master_annotations(dist_dir: Path, variant: str) -> None:
    """The default experiment is that of experiments/cases.toml; its step is in OMSimulator's
    annotation of the system and in the Open Simulation Platform's of the DefaultExperiment
    (libcosim's fixed-step algorithm)."""
    root = ssd_root(archive(dist_dir, variant))
    experiment = root.find("ssd:DefaultExperiment", NS)
    assert float(experiment.get("startTime")) == 0.0
    assert float(experiment.get("stopTime")) == EXPERIMENTS.t_stop
    masters = root.findall(
        "ssd:System/ssd:Annotations/ssc:Annotation[@type='org.openmodelica']"
        "/oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster",
        NS,
    )
    assert len(masters) == 1
    assert float(masters[0].get("stepSize")) == EXPERIMENTS.step
    algorithms = experiment.findall(
        "ssd:Annotations/ssc:Annotation[@type='com.opensimulationplatform']/osp:Algorithm/osp:FixedStepAlgorithm", NS
    )
    assert len(algorithms) == 1
    assert float(algorithms[0].get("baseStepSize")) == EXPERIMENTS.step


@pytest.mark.parametrize("variant", VARIANTS)
def test_nothing_omsimulator_reads_as_wrong_or_deprecated(dist_dir: Path, variant: str) -> None:
    """OMSimulator 3.0 loads an SSP with "Wrong/deprecated content detected but successfully
    loaded. Please re-export the SSP file" (``logWarning_deprecated``) when its reader meets:

    - an SSD ``version`` "Draft20180219" (``Model::importFromSnapshot``, Model.cpp);
    - a DefaultExperiment without an ``ssd:Annotations/ssc:Annotation`` (Model.cpp, the
      ``default_experiment`` branch of ``Model::importFromSnapshot``: it looks for the first
      ``ssc:Annotation`` and warns when there is none; this is what the SSP of before warned
      for), or whose first ``org.openmodelica`` annotation has no ``oms:Annotations``;
    - an ``ssd:Annotations`` of the system holding ``ssd:Annotation`` instead of
      ``ssc:Annotation``, or an ``org.openmodelica`` annotation without ``oms:Annotations``
      (``System::importFromSnapshot``, System.cpp; the same in ``Model::getSystemType``);
    - an inline ParameterBinding holding ``ssv:ParameterSet`` directly instead of inside
      ``ssd:ParameterValues`` (``Values::importFromSnapshot``, Values.cpp, and System.cpp).
    """
    root = ssd_root(archive(dist_dir, variant))
    assert root.get("version") == "1.0"

    def annotations_ok(annotations: Any) -> None:
        first = annotations.find("ssc:Annotation", NS)
        assert first is not None, "an ssd:Annotations without ssc:Annotation"
        assert annotations.find("ssd:Annotation", NS) is None
        if first.get("type") == "org.openmodelica":
            assert first.find("oms:Annotations", NS) is not None

    experiment = root.find("ssd:DefaultExperiment", NS)
    default_annotations = experiment.find("ssd:Annotations", NS)
    assert default_annotations is not None, "a DefaultExperiment without annotations"
    annotations_ok(default_annotations)
    for annotations in root.iter(f"{{{NS['ssd']}}}Annotations"):
        annotations_ok(annotations)
    for binding in root.iter(f"{{{NS['ssd']}}}ParameterBinding"):
        assert binding.find("ssv:ParameterSet", NS) is None


def test_fmpy_command_line_runs_the_ssp(ssp: Path, tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "fmpy.ssp.simulate", str(ssp), "--stop-time", "2"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr


def ssp_run(ssp: Path, h: float, t_stop: float, disturbance: Disturbance | None) -> Any:
    """fmpy's SSP master with the SSD's own parameter binding (fmpy does not apply bindings by
    itself: the set is handed to ``simulate_ssp``, with the names prefixed by the component),
    the disturbance through the system inputs of the _io archive."""
    ssd = read_ssd(str(ssp))
    (controller,) = [c for c in ssd.system.elements if c.name == "controller"]
    (own,) = [s for b in controller.parameterBindings for s in b.parameterValues]
    parameter_set = ParameterSet(name=own.name)
    for p in own.parameters:
        parameter_set.parameters.append(Parameter(name=f"controller.{p.name}", type=p.type, value=p.value))
    inputs = {}
    if disturbance is not None:
        def d_p(t: float) -> float:
            return disturbance.at(t)[0]

        def d_y(t: float) -> float:
            return disturbance.at(t)[1]

        inputs = {"d_p": d_p, "d_y": d_y}
    return simulate_ssp(str(ssp), stop_time=t_stop, step_size=h, parameter_set=parameter_set, input=inputs)


@pytest.mark.parametrize("variant", VARIANTS)
def test_fmpy_ssp_master_equals_our_jacobi_master(dist_dir: Path, variant: str, plant_fmu: Path, controller_fmu: Path) -> None:
    """Same FMUs, same scheme: fmpy's row k holds the values after its step k (time t_k+1)."""
    h, t_stop = EXPERIMENTS.step, EXPERIMENTS.t_stop
    result = ssp_run(archive(dist_dir, variant), h, t_stop, disturbance=None)
    # The SSD binds the references to 1 rad (test_parameter_sets_are_the_named_controllers_of_cases_toml).
    ours = simulate(plant_fmu, controller_fmu, Experiment(reference=lambda t: (1.0, 1.0), t_stop=t_stop, step=h), scheme="jacobi")
    n = len(ours.time) - 1
    assert len(result) >= n
    system = "" if variant.endswith("_io.ssp") else "plant."  # the _io archive's system outputs
    for fmpy_name, our_name in (
        (f"{system}pitch", "plant.pitch"),
        (f"{system}yaw", "plant.yaw"),
        ("plant.pitch_rate", "plant.pitch_rate"),
        ("plant.V_p", "plant.V_p"),
        ("plant.V_y", "plant.V_y"),
    ):
        np.testing.assert_allclose(result[fmpy_name][:n], ours[our_name][1:], rtol=0, atol=1e-9, err_msg=fmpy_name)


@pytest.mark.parametrize("case_key", ["nominal", "disturbance"])
def test_fmpy_ssp_result_matches_our_cosimulation_in_the_limit(
    ssp_io: Path, plant_fmu: Path, controller_fmu: Path, case_key: str
) -> None:
    """fmpy's Jacobi run of the SSP and our Gauss-Seidel run of the case differ by O(h) (about
    1e-2 rad at h = 1 ms); their Richardson extrapolations 2 y(h/2) - y(h) are each within 1e-4 rad
    of the exact closed loop (test_cosim_closed_loop.py), so they agree within 2e-4 rad."""
    case = EXPERIMENTS.case(case_key)
    h, t_stop = EXPERIMENTS.step, EXPERIMENTS.t_stop
    ssp_angles = []
    gs_angles = []
    for step in (h, h / 2):
        result = ssp_run(ssp_io, step, t_stop, case.disturbance)
        exp = cases.experiment(load_fmu(plant_fmu), case, "nonlinear", "pi_sfb_pio", step, t_stop)
        gs = simulate(plant_fmu, controller_fmu, exp)
        stride = int(round(h / step))
        # gs sample stride*k is t = k h; fmpy's row j is t = (j + 1) step
        k = np.arange(1, int(round(t_stop / h)) + 1)
        rows = k * stride - 1
        ssp_angles.append(np.column_stack((result["pitch"][rows], result["yaw"][rows])))
        gs_angles.append(np.column_stack((gs["plant.pitch"][k * stride], gs["plant.yaw"][k * stride])))
    ssp_limit = 2 * ssp_angles[1] - ssp_angles[0]
    gs_limit = 2 * gs_angles[1] - gs_angles[0]
    raw = float(np.max(np.abs(ssp_angles[0] - gs_angles[0])))
    limit = float(np.max(np.abs(ssp_limit - gs_limit)))
    print(f"{case_key}: |SSP - ours| at h = 1 ms: {raw:.3e} rad; extrapolated: {limit:.3e} rad")
    assert limit < 2e-4
