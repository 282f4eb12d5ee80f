"""Shared fixtures: the repository root (tests run from it, as the command line's paths are
relative to it) and the `tensile` binary built by `cargo build --release` (or `cargo test
--release`), to compare the Python runs with."""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def in_repo(monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(ROOT)
    return ROOT


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `tensile` binary: $TENSILE_BIN, else target/release/tensile (built by the root
    package's `cargo test --release`; under $CARGO_TARGET_DIR when that is set). Missing, the
    CLI comparisons are skipped, except under CI=true where they fail."""
    env = os.environ.get("TENSILE_BIN")
    target = Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target")
    path = Path(env) if env else target / "release" / "tensile"
    if not path.is_file():
        found = shutil.which("tensile")
        if found and not env:
            path = Path(found)
        elif os.environ.get("CI") == "true":
            pytest.fail(f"no tensile binary at {path}: run `cargo build --release` first")
        else:
            pytest.skip(f"no tensile binary at {path} (cargo build --release)")
    return path


def run_cli(cli: Path, *args: str) -> subprocess.CompletedProcess:
    """Runs the binary from the repository root; fails the test on a non-zero exit."""
    p = subprocess.run([str(cli), *args], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, f"tensile {' '.join(args)} exited {p.returncode}:\n{p.stderr}"
    return p


def read_csv(path: Path) -> tuple:
    """A tensile trace CSV as (columns, rows of floats) parsed by Python's own float()."""
    with open(path, newline="", encoding="utf-8") as f:
        table = list(csv.reader(f))
    return table[0], [[float(x) for x in row] for row in table[1:]]


def same_bits(a, b) -> bool:
    """Whether two float arrays are equal number for number (NaN equal to NaN, -0 to -0 only)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a), np.signbit(b))
