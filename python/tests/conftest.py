"""Fixtures of the package's tests: the repository, the `idapbc` binary they compare with."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `idapbc` binary: $IDAPBC_BIN, else target/{release,debug}/idapbc (under
    $CARGO_TARGET_DIR when set). A missing binary fails the test (scripts/test.sh builds it
    before pytest runs), it never skips."""
    env = os.environ.get("IDAPBC_BIN")
    candidates = [Path(env)] if env else []
    for target in filter(None, [os.environ.get("CARGO_TARGET_DIR"), str(ROOT / "target")]):
        candidates += [Path(target) / "release" / "idapbc", Path(target) / "debug" / "idapbc"]
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    pytest.fail(f"no idapbc binary (looked at {', '.join(map(str, candidates))}); "
                "build it with `cargo build -p idapbc` or set IDAPBC_BIN")


def run(cli: Path, *args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    r = subprocess.run([str(cli), *args], cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"idapbc {' '.join(args)} failed ({r.returncode}):\n{r.stderr}")
    return r
