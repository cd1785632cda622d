"""Shared fixtures: FMUs are built by the Makefile on first use (a no-op when up to date)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def make(*targets: str) -> None:
    done = subprocess.run(["make", "-C", str(ROOT), "--no-print-directory", *targets], capture_output=True,
                          text=True)
    if done.returncode != 0:
        raise RuntimeError(f"make {' '.join(targets)} failed:\n{done.stdout}\n{done.stderr}")


def product_fmu(name: str) -> Path:
    make(f"fmus/{name}.fmu")
    return ROOT / "fmus" / f"{name}.fmu"


def test_fmu(name: str) -> Path:
    make(f"build/test_fmus/{name}.fmu")
    return ROOT / "build" / "test_fmus" / f"{name}.fmu"


test_fmu.__test__ = False  # a helper, not a test


@pytest.fixture(scope="session")
def built_fmus() -> Path:
    """Builds every FMU (fmus/ and build/test_fmus/); returns the repository root."""
    make("fmus", "test-fmus")
    return ROOT


@pytest.fixture(scope="session")
def damping_knee_fmu() -> Path:
    return product_fmu("damping_knee")


@pytest.fixture(scope="session")
def powered_knee_fmu() -> Path:
    return product_fmu("powered_knee")
