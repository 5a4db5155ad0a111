"""The readers against files the program wrote: an SPH run, its rendered frames correlated
in both modes, and the comparison; each read compared with what the program itself says
(`grainflow info`, the per-pair CSV files, the JSON summary of compare)."""
import json
import re

import numpy as np
import pytest

import grainflow
from conftest import CAMERA, COLUMN, run

PAIRS = 5


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    run("simulate", "-q", *COLUMN, "--time.end", "0.03", "--output.snapshot_interval", "0.005",
        "--output.file", d / "sim.h5")
    run("render", "-q", d / "sim.h5", "--camera.width", "192", "--camera.height", "128", *CAMERA,
        "--time.start", "0.01", "-n", PAIRS + 1, "-o", d / "f_%02d.png", "--truth", d / "truth.h5")
    dic = [*CAMERA, "--camera.y_axis", "up", "--camera.start_time", "0.01", "--facet", "24",
           "--step", "12", "--images", d / "f_%02d.png"]
    run("correlate", "-q", *dic, "--csv", "-o", d / "dic.h5")
    run("correlate", "-q", *dic, "--mode", "lagrangian", "-o", d / "track.h5")
    run("compare", "-q", "--dic", d / "dic.h5", "--sph", d / "sim.h5", "-o", d / "cmp.h5",
        "--profiles.lines", "20,60,170,60", "--region.boxes", "foot=0,0,0.02,0.01,top=0,0.01,0.04,0.03")
    run("compare", "-q", "--dic", d / "track.h5", "--sph", d / "sim.h5", "-o", d / "cmp_track.h5")
    return d


def info(path):
    """`grainflow info`: the stage counts and every dataset's units."""
    text = run("info", path).stdout
    counts = {m[0]: int(m[1]) for m in re.findall(r"^  (frames|stages|snapshots) +(\d+)$", text,
                                                  re.M)}
    units = dict(re.findall(r"^    (/\S+) .*\[([^\]]*)\]", text, re.M))
    return counts, units


def test_dic_result_matches_the_program(runs):
    d = grainflow.read_dic(runs / "dic.h5")
    counts, units = info(runs / "dic.h5")
    assert d["kind"] == "dic" and d["complete"] and not d["lagrangian"]
    assert len(d["time"]) == counts["stages"] == PAIRS
    assert d["units"]["vx"] == units["/fields/vx"] == "m/s"
    assert d["units"]["u"] == units["/fields/u"] == "px"
    cam = d["camera"]
    assert cam["fps"] == 1000 and cam["scale"] == pytest.approx(0.25e-3)
    assert cam["origin"] == [8, 124] and cam["y_axis"] == "up"
    assert cam["clock"] == "frame rate"  # image files carry no time stamps
    np.testing.assert_allclose(d["time"], 0.01 + (np.arange(PAIRS) + 0.5) / 1000, atol=1e-12)
    np.testing.assert_allclose(d["dt"], 1e-3, rtol=1e-12)
    assert d["facet"] == [24, 24]
    ny, nx = d["x"].shape
    for k in range(PAIRS):
        # x, y, u, v, vx, vy, zncc, status, sigma_u, ... from the run's memory, not its file
        csv = np.loadtxt(runs / f"dic_pair_{k:04d}.csv", delimiter=",", skiprows=1)
        np.testing.assert_array_equal(d["x"].ravel(), csv[:, 0])
        np.testing.assert_array_equal(d["y"].ravel(), csv[:, 1])
        np.testing.assert_allclose(d["fields"]["u"][k].ravel(), csv[:, 2], rtol=0, atol=1e-6)
        np.testing.assert_allclose(d["fields"]["v"][k].ravel(), csv[:, 3], rtol=0, atol=1e-6)
        np.testing.assert_allclose(d["fields"]["vx"][k].ravel(), csv[:, 4], rtol=1e-6,
                                   atol=1e-9)
        np.testing.assert_array_equal(d["fields"]["status"][k].ravel(), csv[:, 7])
        assert d["fields"]["status"].dtype == np.uint8
    valid = d["fields"]["status"] == 0
    assert valid.mean() > 0.5  # most of the image is the column
    # the velocity is the displacement times scale / dt, y up
    np.testing.assert_allclose(d["fields"]["vy"][valid], -d["fields"]["v"][valid] * 0.25,
                               rtol=1e-5, atol=1e-7)


def test_tracking_result(runs):
    t = grainflow.read_tracking(runs / "track.h5")
    counts, units = info(runs / "track.h5")
    assert t["lagrangian"] and len(t["time"]) == counts["stages"] == PAIRS + 1
    f = t["fields"]
    assert t["units"]["u"] == units["/fields/u"] == "px"
    assert t["units"]["E_xx"] == units["/fields/E_xx"] == "-"
    tracked = f["status"] == 0
    # the current position is the reference position carried by the accumulated motion
    np.testing.assert_allclose((f["x"] - t["x"])[tracked], f["u"][tracked], atol=2e-5)
    np.testing.assert_allclose((f["y"] - t["y"])[tracked], f["v"][tracked], atol=2e-5)
    np.testing.assert_array_equal(t["stages"]["valid"], tracked.sum(axis=(1, 2)))
    assert np.all(f["u"][0][tracked[0]] == 0)
    with pytest.raises(grainflow.InputError, match="Eulerian"):
        grainflow.read_tracking(runs / "dic.h5")


def test_simulation(runs):
    s = grainflow.read_simulation(runs / "sim.h5")
    counts, units = info(runs / "sim.h5")
    assert s["kind"] == "sph"
    assert len(s["time"]) == len(s["snapshots"]) == counts["snapshots"] == 7
    # a snapshot is written at the first step past its time
    np.testing.assert_allclose(s["time"], np.arange(7) * 0.005, atol=1e-4)
    first = s["snapshots"][0]
    # 20 x 15 particles of 2 mm in the 40 x 30 mm column, 1540 kg/m^3
    assert len(first["x"]) == s["stages"]["particles"][0] == 300
    assert first["units"]["x"] == units["/snapshots/000000/x"] == "m"
    assert first["units"]["sxx"] == units["/snapshots/000000/sxx"] == "Pa"
    assert first["mass"].sum() == pytest.approx(1540 * 0.04 * 0.03, rel=0.01)
    assert np.all(first["vx"] == 0)
    last = s["snapshots"][-1]
    assert last["vy"].min() < -0.05  # falling
    np.testing.assert_allclose(last["volume"], last["mass"] / last["density"], rtol=1e-12)
    assert s["smoothing_length"] > 0.002
    only = grainflow.read_simulation(runs / "sim.h5", snapshots=[6])
    np.testing.assert_array_equal(only["snapshots"][0]["x"], last["x"])
    with pytest.raises(grainflow.InputError, match="no snapshot 7"):
        grainflow.read_simulation(runs / "sim.h5", snapshots=[7])


def test_comparison(runs):
    c = grainflow.read_compare(runs / "cmp.h5")
    summary = json.loads((runs / "cmp.json").read_text())
    assert c["kind"] == "compare"
    assert c["metrics"]["vy"].shape == (PAIRS, 8)
    assert c["units"]["diff_vx"] == "m/s"
    assert c["metric_columns"] == ["count", "coverage", "bias", "rmse", "mae", "nrmse",
                                   "pearson", "within_2_sigma"]
    np.testing.assert_allclose(c["time"], [s["time"] for s in summary["per_stage"]], rtol=1e-9)
    for k, stage in enumerate(summary["per_stage"]):
        for component in ("vx", "vy", "speed"):
            for column, name in enumerate(c["metric_columns"]):
                expected = stage[component][name]
                if expected is None:  # null in the JSON: undefined
                    assert np.isnan(c["metrics"][component][k, column]), (k, component, name)
                    continue
                assert c["metrics"][component][k, column] == pytest.approx(
                    expected, rel=1e-8), (k, component, name)
    assert c["units"]["sim_time"] == "s" and c["units"]["x"] == "px"
    f = c["fields"]
    both = f["both"] == 1
    np.testing.assert_allclose(f["diff_vx"][both], (f["dic_vx"] - f["sph_vx"])[both], atol=1e-6)
    assert c["profiles"]["line0"]["dic_speed"].shape == (PAIRS, 101)
    # The named regions, each as /metrics, against the JSON's per-stage regions.
    assert sorted(c["regions"]) == ["foot", "top"]
    for name, region in c["regions"].items():
        assert region["units"]["vy"] == "m/s"
        assert region["vy"].shape == (PAIRS, 8)
        for k, stage in enumerate(summary["per_stage"]):
            for component in ("vx", "vy", "speed"):
                for column, metric in enumerate(c["metric_columns"]):
                    expected = stage["regions"][name][component][metric]
                    got = region[component][k, column]
                    if expected is None:
                        assert np.isnan(got), (name, k, component, metric)
                    else:
                        assert got == pytest.approx(expected, rel=1e-8), (name, k, component, metric)
    # The two boxes split the column's facets: their counts add up to at most the whole's.
    counts = c["regions"]["foot"]["vy"][:, 0] + c["regions"]["top"]["vy"][:, 0]
    assert np.all(counts <= c["metrics"]["vy"][:, 0])
    assert np.all(c["regions"]["foot"]["vy"][:, 0] > 0)


def test_tracking_comparison(runs):
    """A Lagrangian result compared on its moving points: the positions per stage."""
    c = grainflow.read_compare(runs / "cmp_track.h5")
    assert c["regions"] == {}
    stages = PAIRS  # the tracking file's stages 1..PAIRS (stage 0 holds no velocity)
    assert c["metrics"]["vy"].shape == (stages, 8)
    np.testing.assert_array_equal(c["dic_pair"], np.arange(1, PAIRS + 1))
    f = c["fields"]
    assert f["x"].shape == f["dic_vx"].shape and c["units"]["x_m"] == "m"
    t = grainflow.read_tracking(runs / "track.h5")
    both = f["both"] == 1
    assert both.sum() > 0
    # The compared positions are the tracked facets' mid-positions.
    mid = 0.5 * (t["fields"]["x"][:-1] + t["fields"]["x"][1:])
    np.testing.assert_allclose(f["x"][both], mid[both], atol=1e-9)
    # The camera: 0.25 mm/px from the foot at (8, 124) px.
    np.testing.assert_allclose(f["x_m"][both], (f["x"][both] - 8) * 0.25e-3, atol=1e-12)
    assert np.all(c["metrics"]["vy"][:, 3] < 0.03)


def test_any_file_and_bad_files(runs, tmp_path):
    t = grainflow.read(runs / "truth.h5")
    assert t["kind"] == "render_truth"
    assert t["datasets"]["/truth/u"].shape == (PAIRS, 128, 192)
    assert t["units"]["/truth/u"] == "px"
    assert t["attributes"]["grainflow_kind"] == "render_truth"
    with pytest.raises(grainflow.InputError, match="nothing.h5: file not found"):
        grainflow.read_dic(tmp_path / "nothing.h5")
    with pytest.raises(OSError, match="sim.h5"):
        grainflow.read_dic(runs / "sim.h5")
    (tmp_path / "text.h5").write_text("not HDF5")
    with pytest.raises(grainflow.InputError, match="not an HDF5 file"):
        grainflow.read_simulation(tmp_path / "text.h5")
