"""The command lines a user types, as a new user meets them: exit codes and messages of the
xtasks, of ``heli_sweep`` and ``heli_design``, and the FMUs' error messages reaching fmpy's
default logger without ``--debug-logging``.

Exit codes: 0 success, 1 a failure of the task (with an ``error:`` line that says why), 2 a
usage error (clap's convention: unknown option, subcommand or combination).
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest

from heli_cosim.rust_binaries import design_binary, sweep_binary


def _run(args: Sequence[str | Path], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=1800)


def _cargo() -> str:
    return os.environ.get("CARGO", "cargo")


def test_unknown_task_and_option_are_usage_errors(project_root: Path) -> None:
    typo = _run([_cargo(), "xtask", "tset"], project_root)
    assert typo.returncode == 2, typo.stderr
    assert "unrecognized subcommand 'tset'" in typo.stderr and "'test'" in typo.stderr
    bogus = _run([_cargo(), "xtask", "dist", "--bogus"], project_root)
    assert bogus.returncode == 2, bogus.stderr
    assert "unexpected argument '--bogus'" in bogus.stderr


def test_sweep_help_prints_the_help_and_does_nothing_else(project_root: Path, tmp_path: Path) -> None:
    out = tmp_path / "help_out"
    r = _run([_cargo(), "xtask", "sweep", "--help", "--out", out], project_root)
    assert r.returncode == 0, r.stderr
    assert "--samples" in r.stdout and "claims" in r.stdout
    assert "error" not in r.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--samples", "0"], "--samples must be at least 1"),
        (["--spread", "-0.5"], "--spread must be in [0, 1), not -0.5"),
        (["--spread", "1"], "--spread must be in [0, 1), not 1"),
        (["--controllers", "pid"], 'unknown controller "pid" (known: pi_sfb_pio, paper, lqr, claims)'),
        (["--case", "uncertainty_plus20"], "case uncertainty_plus20 scales the plant's parameters"),
        (["--case", "hardware_step_saturated", "--plant", "linear"], "does not run on the linear plant"),
    ],
)
def test_sweep_refuses_bad_options_with_the_reason(
    project_root: Path, dist_dir: Path, tmp_path: Path, args: list[str], message: str
) -> None:
    r = _run([sweep_binary(project_root), "--dist", dist_dir, "sweep", *args, "--out", tmp_path], project_root)
    assert r.returncode == 1, r.stderr
    assert r.stderr.startswith("heli_sweep: error: ") and message in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "samples.csv").exists()


def test_design_options_of_the_other_objective_are_usage_errors(project_root: Path) -> None:
    exe = design_binary(project_root)
    r = _run([exe, "--objective", "claims", "--write"], project_root)
    assert r.returncode == 2 and "belong to the robustness objective" in r.stderr, r.stderr
    r = _run([exe, "--write-set", "x.json"], project_root)
    assert r.returncode == 2 and "belong to --objective claims" in r.stderr, r.stderr
    r = _run([exe, "--python", "python3"], project_root)
    assert r.returncode == 2 and "--bench" in r.stderr, r.stderr


def test_fmpy_shows_why_a_start_value_is_refused_without_debug_logging(plant_fmu: Path) -> None:
    """fmpy with its default logger (no debug logging), from the command line and from Python:
    the FMU's reason is printed (fmpy shows it as ``[ERROR] fmi2SetReal: ...``), and numbers are
    short (1e300, not a 301-digit decimal)."""
    cli = _run([sys.executable, "-m", "fmpy", "simulate", plant_fmu, "--start-values", "m", "-1"], plant_fmu.parent)
    assert cli.returncode != 0
    assert "fmi2SetReal: m = -1 is below its minimum 0" in cli.stdout + cli.stderr, cli.stdout + cli.stderr
    script = f"from fmpy import simulate_fmu; simulate_fmu({str(plant_fmu)!r}, start_values={{'m': -1e300}})"
    api = _run([sys.executable, "-c", script], plant_fmu.parent)
    assert api.returncode != 0
    assert "fmi2SetReal: m = -1e300 is below its minimum 0" in api.stdout + api.stderr, api.stdout + api.stderr
