"""Reading a file that a running `grainflow simulate` holds open for writing: the module
reads its finished snapshots and does not stop the writer; HDF5's default file lock keeps
other readers out unless HDF5_USE_FILE_LOCKING=FALSE (h5dump stands for h5py here: the
same library and the same variable)."""
import os
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest

import grainflow
from conftest import COLUMN, grainflow_binary, run


def snapshots(path):
    try:
        return len(grainflow.read_simulation(path, snapshots=[])["time"])
    except grainflow.InputError:
        return 0  # not created yet, or no snapshot in it yet


def wait_for(path, count, writer, seconds=120):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        assert writer.poll() is None, f"the writer stopped early: {writer.stderr.read()}"
        n = snapshots(path)
        if n >= count:
            return n
        time.sleep(0.05)
    pytest.fail(f"{path} did not reach {count} snapshots in {seconds} s")


def test_read_while_simulate_writes(tmp_path):
    out = tmp_path / "live.h5"
    env = {k: v for k, v in os.environ.items() if k != "HDF5_USE_FILE_LOCKING"}
    env["OMP_NUM_THREADS"] = "1"
    writer = subprocess.Popen(
        [grainflow_binary(), "simulate", "-q", *COLUMN, "--time.end", "100",
         "--output.snapshot_interval", "0.01", "--output.file", str(out)],
        stderr=subprocess.PIPE, text=True, env=env)
    try:
        seen = wait_for(out, 2, writer)
        s = grainflow.read_simulation(out)
        assert writer.poll() is None  # read while the writer holds the file
        assert len(s["snapshots"]) >= seen
        np.testing.assert_allclose(s["time"][:2], [0, 0.01], atol=1e-4)
        assert all(len(snap["x"]) == 300 for snap in s["snapshots"])
        assert s["attributes"]["complete"] == 0

        h5dump = shutil.which("h5dump")
        if h5dump:
            locked = subprocess.run([h5dump, "-H", str(out)], capture_output=True, text=True,
                                    env=env)
            assert locked.returncode != 0
            assert "lock" in (locked.stdout + locked.stderr).lower()
            # Without the lock h5dump opens it; a read that meets the writer's flush can find
            # the file between two writes and fails (the module tries again), so a few tries.
            for _ in range(20):
                unlocked = subprocess.run([h5dump, "-H", str(out)], capture_output=True,
                                          text=True, env={**env, "HDF5_USE_FILE_LOCKING": "FALSE"})
                if unlocked.returncode == 0:
                    break
                time.sleep(0.05)
            assert unlocked.returncode == 0, unlocked.stderr
            assert 'GROUP "snapshots"' in unlocked.stdout
        else:
            print("h5dump not installed (hdf5-tools): the default lock is not shown")

        # The writer goes on while being read.
        assert wait_for(out, len(s["snapshots"]) + 2, writer) >= len(s["snapshots"]) + 2
    finally:
        if writer.poll() is None:
            writer.send_signal(signal.SIGINT)
        writer.wait(120)
    assert writer.returncode == 130  # stopped by the interrupt, as a user's Ctrl-C
    done = grainflow.read_simulation(out, snapshots=[])
    assert len(done["time"]) >= seen + 2


def test_read_while_correlate_writes(tmp_path):
    run("synth", "-q", "--motion", "translation", "--ux", "0.3", "--uy", "0.1", "--frames", "120",
        "--image.width", "256", "--image.height", "256", "-o", tmp_path / "f_%03d.png",
        "--truth", tmp_path / "truth.h5")
    out = tmp_path / "live.h5"
    writer = subprocess.Popen(
        [grainflow_binary(), "correlate", "-q", "--images", str(tmp_path / "f_%03d.png"),
         "--facet", "21", "--step", "4", "--fps", "1000", "--scale", "0.1", "-o", str(out)],
        stderr=subprocess.PIPE, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    try:
        deadline = time.monotonic() + 120
        pairs = 0
        while pairs < 2 and time.monotonic() < deadline:
            assert writer.poll() is None, f"the writer stopped early: {writer.stderr.read()}"
            try:
                d = grainflow.read_dic(out, fields=["u", "v"])
                pairs = len(d["time"])
            except grainflow.InputError:
                pass  # not created yet
            time.sleep(0.05)
        assert pairs >= 2
        assert writer.poll() is None  # read while the writer holds the file
        assert not d["complete"]
        valid = d["fields"]["status"] == 0
        assert abs(np.median(d["fields"]["u"][valid]) - 0.3) < 0.01
        assert abs(np.median(d["fields"]["v"][valid]) - 0.1) < 0.01
    finally:
        if writer.poll() is None:
            writer.send_signal(signal.SIGINT)
        writer.wait(120)
    assert writer.returncode == 130
