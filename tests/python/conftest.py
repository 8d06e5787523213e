"""Fixtures of the Python tests: the package under test (PYTHONPATH=build/python, set by CTest),
the `ductile` executable for cross-checks (DUCTILE_EXE) and the repository (DUCTILE_SOURCE_DIR)."""

import os
import subprocess

import pytest

ROOT = os.environ.get("DUCTILE_SOURCE_DIR", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
EXE = os.environ.get("DUCTILE_EXE", os.path.join(ROOT, "build", "ductile"))
CHECKPOINTS = os.path.join(ROOT, "docs", "results", "goal_conditioned", "checkpoints")


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def exe():
    if not os.access(EXE, os.X_OK):
        pytest.fail(f"the ductile executable is not at {EXE} (set DUCTILE_EXE)")
    return EXE


def same_build(exe):
    """True if the executable and the package were built alike (both -march=native, or both
    portable): only then are their floating-point results equal bit for bit."""
    import ductile

    out = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout
    return ("(native build)" in out) == bool(ductile._ductile.native_build)


def run(exe, *args, check=True):
    p = subprocess.run([exe, *args], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"ductile {' '.join(args)} exited {p.returncode}: {p.stderr}")
    return p


def read_csv(path):
    import csv

    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]
