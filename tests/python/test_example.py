"""docs/python_example.py runs as written and says what it measured."""
import os
import re
import subprocess
import sys


def test_example_runs():
    script = os.path.join(os.environ["GRAINFLOW_SOURCE_DIR"], "docs", "python_example.py")
    result = subprocess.run([sys.executable, script], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    print(result.stdout)
    for axis in "uv":
        bias, scatter = map(float, re.search(axis + r": bias (\S+) px, scatter (\S+) px",
                                             result.stdout).groups())
        assert abs(bias) < 0.01 and scatter < 0.02
