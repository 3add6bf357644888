"""heli_cosim.cases: experiments/cases.toml as the loader reads it, and the start values of a run
merged as src/experiment.rs merges them.

Oracles: the file's documented content (the same facts the Rust loader's unit tests check), the
merge order of src/experiment.rs on a constructed file in which every source sets the same
variables, and the plant FMU's model description for the nominal parameters. That the merged
values configure the FMUs exactly as the Rust master does is test_sweep_master.py's job.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest

from heli_cosim import cases
from heli_cosim.cases import EXPERIMENTS
from heli_cosim.cosim import load_fmu


def test_the_experiments_file_parses() -> None:
    assert (EXPERIMENTS.t_stop, EXPERIMENTS.step) == (10.0, 1e-3)
    assert EXPERIMENTS.controller_names == ("pi_sfb_pio", "paper", "lqr", "claims")
    assert EXPERIMENTS.plant_names == ("nonlinear", "linear")
    assert EXPERIMENTS.case_keys == (
        "nominal", "disturbance", "uncertainty_plus20", "uncertainty_minus20", "hardware_step_saturated"
    )  # fmt: skip
    d = EXPERIMENTS.case("disturbance")
    assert d.disturbance_at(2.999) == (0.0, 0.0) and d.disturbance_at(3.0) == (1.0, 1.0)
    assert d.window(10.0) == (3.0, 10.0) and EXPERIMENTS.case("nominal").window(10.0) is None
    hw = EXPERIMENTS.case("hardware_step_saturated")
    assert hw.runs_on("nonlinear") and not hw.runs_on("linear")
    assert hw.plant_start["saturation"] is True and hw.controller_start["saturation"] is True
    assert EXPERIMENTS.controller("lqr").start_values() == {"mode": "lqr"}
    claims = EXPERIMENTS.controller("claims").start_values()
    assert claims["mode"] == "pi_sfb_pio" and claims["T_aw"] == 0.05
    # The FMU's defaults are the robust design; the paper-method set is a named set (plain PI).
    assert EXPERIMENTS.controller("pi_sfb_pio").start_values() == {"mode": "pi_sfb_pio"}
    paper = EXPERIMENTS.controller("paper").start_values()
    assert paper["mode"] == "pi_sfb_pio" and paper["b[1]"] == paper["b[2]"] == 1.0
    with pytest.raises(KeyError, match="known: pi_sfb_pio, paper, lqr, claims"):
        EXPERIMENTS.controller("proposed")


def test_nominal_parameters_are_the_plant_defaults(plant_fmu: Path) -> None:
    unit = load_fmu(plant_fmu)
    nominal = cases.nominal_parameters(unit)
    assert tuple(nominal) == EXPERIMENTS.uncertain_parameters
    assert "g" not in nominal and nominal["K_pp"] == 0.204 and nominal["l"] == 0.186


def _write(directory: Path, toml: str) -> Path:
    (directory / "set.json").write_text(json.dumps({"controller_start": {"k": 3.0, "kp[1]": 3.0}}))
    path = directory / "cases.toml"
    path.write_text(toml)
    return path


LAYERED = """
t_stop = 2
step = 0.5
uncertain_parameters = ["K_pp"]

[[plants]]
name = "p"
title = "plant p"
plant_start = { a = 1, b = 1, flag = true }
controller_start = { k = 1, j = 1, i = 1, h = 1 }

[[controllers]]
name = "c"
title = "controller c"
controller_start = { mode = "lqr", k = 2, j = 2, i = 2 }
parameter_set = "set.json"

[[cases]]
key = "x"
title = "case x"
reference = [0.5, 1]
parameter_scale = 1.5
plant_start = { b = 2, K_pp = 7 }
controller_start = { k = 4 }
"""


def test_later_sources_override_earlier_ones(tmp_path: Path) -> None:
    e = cases.load(_write(tmp_path, LAYERED))
    case, plant, controller = e.case("x"), e.plant("p"), e.controller("c")
    assert case.reference == (0.5, 1.0) and case.disturbance is None and case.plants is None
    # plant: plant model < case < the scaled parameters (a case cannot set them directly).
    start = cases.plant_start_values(case, plant, {"K_pp": 0.25})
    assert start == {"a": 1.0, "b": 2.0, "flag": True, "K_pp": 0.375}
    # controller: plant model < controller < its parameter set < case.
    assert cases.controller_start_values(case, plant, controller) == {
        "k": 4.0, "j": 2.0, "i": 2.0, "h": 1.0, "mode": "lqr", "kp[1]": 3.0,
    }  # fmt: skip
    # Types as the file gives them: numbers are Reals, true/false Booleans, strings items.
    assert isinstance(start["a"], float) and start["flag"] is True


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t.replace('reference = [0.5, 1]', 'reference = [0.5, 1]\nonset = 3'), "unknown \\['onset'\\]"),
        (lambda t: t.replace('key = "x"', 'key = "x"\nplants = ["q"]'), "unknown plant q"),
        (lambda t: t.replace("reference = [0.5, 1]", "reference = [0.5]"), "not a pair"),
        (lambda t: t.replace("step = 0.5", ""), "missing \\['step'\\]"),
        (lambda t: t.replace("parameter_scale = 1.5", 'parameter_scale = "big"'), "not a number"),
    ],
)
def test_malformed_files_are_rejected(tmp_path: Path, edit: Callable[[str], str], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        cases.load(_write(tmp_path, edit(LAYERED)))


def test_a_parameter_set_must_hold_finite_numbers(tmp_path: Path) -> None:
    path = _write(tmp_path, LAYERED)
    (tmp_path / "set.json").write_text('{"controller_start": {"k": NaN}}')
    with pytest.raises(ValueError, match="k is not finite"):
        cases.load(path)
