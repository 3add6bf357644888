"""The Python package, its scripts and its tests are clean under ``mypy --strict``.

The settings (strictness, the untyped third-party packages) are in ``python/pyproject.toml``.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def test_mypy_strict_is_clean(project_root: Path) -> None:
    python_dir = project_root / "python"
    targets = [python_dir / name for name in ("heli_cosim", "scripts", "tests", "examples/hosts")]
    run = subprocess.run(
        [
            sys.executable, "-m", "mypy", "--strict",
            "--config-file", str(python_dir / "pyproject.toml"),
            # Inside the git-ignored cargo target directory, so repeated runs are fast.
            "--cache-dir", str(project_root / "target" / "mypy-cache"),
            *(str(t) for t in targets if t.is_dir()),
        ],
        cwd=project_root, capture_output=True, text=True, timeout=600,
    )
    assert run.returncode == 0, run.stdout + run.stderr
