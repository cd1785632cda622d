"""The plant's own N_Vector operations (plant_src/vector_ops.c) against SUNDIALS' serial vector, bit for bit.

The Co-Simulation plant runs CVODE on them because Debian's SUNDIALS archives are built without optimization;
they must compute exactly what SUNDIALS computes (tests/c/vector_ops_check.c lists the cases), so that the
plant's results do not depend on which of the two is linked.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "fmu_common"))

from build_fmu import CFLAGS  # noqa: E402


def test_vector_ops_are_bit_identical_to_sundials(tmp_path: Path) -> None:
    compiler = shutil.which("gcc")
    if compiler is None:
        pytest.fail("gcc is needed to build the plant; it is not on PATH")
    table = yaml.safe_load((ROOT / "plant_src" / "model.yaml").read_text())
    archives = [a for a in table["link"] if "sundials" in a]  # the plant links these (model.yaml)
    flags = [f for f in CFLAGS if f not in ("-fPIC", "-fvisibility=hidden")]
    program = tmp_path / "vector_ops_check"
    subprocess.run([compiler, *flags, f"-I{ROOT / 'plant_src'}", str(ROOT / "tests" / "c" / "vector_ops_check.c"),
                    str(ROOT / "plant_src" / "vector_ops.c"), *archives, "-lm", "-o", str(program)],
                   check=True, capture_output=True, text=True)
    done = subprocess.run([str(program)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    last = done.stdout.strip().splitlines()[-1]
    assert last.startswith("checked ") and int(last.split()[1]) >= 900, done.stdout  # every case ran
