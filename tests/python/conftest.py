"""Shared fixtures of the Python module's tests: the program and a small run of each kind.

CTest sets GRAINFLOW_BINARY (the built program) and PYTHONPATH (the built module); the
runs are made once per test file in pytest's temporary folder.
"""
import os
import subprocess

import pytest


def grainflow_binary():
    path = os.environ.get("GRAINFLOW_BINARY")
    if not path or not os.path.exists(path):
        pytest.fail("GRAINFLOW_BINARY does not name the built grainflow program")
    return path


def run(*args, cwd=None):
    """Runs the program; a non-zero exit fails the test with its stderr."""
    result = subprocess.run([grainflow_binary(), *map(str, args)], cwd=cwd,
                            capture_output=True, text=True)
    if result.returncode != 0:
        pytest.fail(f"grainflow {' '.join(map(str, args))} exited {result.returncode}:\n"
                    f"{result.stderr}")
    return result


# A 40 x 30 mm column of sand collapsing for 30 ms, filmed at 1000 fps and 0.25 mm/px
# (tests/tools/pipeline_test.cpp makes the same run).
COLUMN = ["--scenario.type", "column_collapse", "--column.width", "0.04",
          "--column.height", "0.03", "--column.floor_length", "0.12",
          "--material.density", "1540", "--material.bulk_modulus", "15e6",
          "--material.shear_modulus", "7e6", "--material.friction_angle", "30",
          "--particles.spacing", "0.002", "--material.stiffness_scale", "0.01"]
CAMERA = ["--scale", "0.25", "--camera.origin", "8,124", "--fps", "1000"]
