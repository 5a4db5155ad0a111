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
    # The series in m/s: 1 px/frame is 0.1 m/s there, so the same bounds times 0.1.
    for axis in ("vx", "vy"):
        bias, scatter = map(float, re.search(axis + r": bias (\S+) m/s, scatter (\S+) m/s",
                                             result.stdout).groups())
        assert abs(bias) < 0.001 and scatter < 0.002
