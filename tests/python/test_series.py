"""grainflow.correlate_series: a speckle series of known constant motion through the
Eulerian series path, its bias and scatter in px and in m/s, the times and units; its
result file read back by the program (plot, export, compare) and agreeing with what
`grainflow correlate` makes of the same frames; and the errors of bad arguments."""
import csv

import numpy as np
import pytest

import grainflow
from conftest import CAMERA, COLUMN, run

UX, UY = 0.6, -0.25      # px per frame (v down), constant over the series
FPS, SCALE = 2000.0, 0.05  # 1/s, mm/px: 1 px/frame is 0.1 m/s
FRAMES = 6


@pytest.fixture(scope="module")
def series():
    s = grainflow.synthesise(frames=FRAMES, width=256, height=192, ux=UX, uy=UY, noise=0.01)
    return s["images"]


def valid_errors(r, key, truth):
    valid = r["status"] == 0
    return r[key][valid] - truth, valid


def test_imposed_motion_in_px_and_m_per_s(series, tmp_path):
    r = grainflow.correlate_series(series, fps=FPS, scale=SCALE, y_axis="up", start_time=0.01,
                                   facet=32, step=16, output=tmp_path / "py.h5")
    n = FRAMES - 1
    assert r["u"].shape == (n,) + r["x"].shape
    assert r["units"]["vx"] == "m/s" and r["units"]["time"] == "s"
    assert r["units"]["u"] == "px" and r["units"]["exx"] == "1/s"
    assert r["units"]["x_m"] == "m"
    np.testing.assert_allclose(r["time"], 0.01 + (np.arange(n) + 0.5) / FPS, atol=1e-12)
    np.testing.assert_allclose(r["dt"], 1 / FPS, rtol=1e-12)
    assert list(r["frame_a"]) == list(range(n)) and list(r["frame_b"]) == list(range(1, n + 1))
    du, valid = valid_errors(r, "u", UX)
    dv, _ = valid_errors(r, "v", UY)
    # y up: vy is minus v; 1 px/frame is SCALE * 1e-3 * FPS = 0.1 m/s.
    per_px = SCALE * 1e-3 * FPS
    dvx, _ = valid_errors(r, "vx", UX * per_px)
    dvy, _ = valid_errors(r, "vy", -UY * per_px)
    print(f"{valid.sum()} valid of {valid.size}; bias u {du.mean():+.5f} v {dv.mean():+.5f} px, "
          f"std u {du.std():.5f} v {dv.std():.5f} px; bias vx {dvx.mean():+.2e} "
          f"vy {dvy.mean():+.2e} m/s, std vx {dvx.std():.2e} vy {dvy.std():.2e} m/s")
    assert valid.mean() > 0.8
    # 1 % noise, 32 px facets: IC-GN's bias is below a thousandth of a pixel and its
    # scatter about 0.006 px (measured); a peak fit alone is off by 0.02-0.1 px (peak
    # locking), a wrong scale, frame rate or y direction by far more in m/s.
    assert abs(du.mean()) < 0.003 and abs(dv.mean()) < 0.003
    assert du.std() < 0.01 and dv.std() < 0.01
    assert abs(dvx.mean()) < 0.003 * per_px and abs(dvy.mean()) < 0.003 * per_px
    assert dvx.std() < 0.01 * per_px and dvy.std() < 0.01 * per_px
    # A translation does not strain: the rates are the scatter's slopes over 3 x 3 facets
    # 0.8 mm apart (about 0.3 1/s); 1 1/s is a stretch of 0.05 % per frame at 2000 fps.
    defined = valid & (r["strain_defined"] == 1)
    exx, vorticity = np.abs(r["exx"][defined]).mean(), np.abs(r["vorticity"][defined]).mean()
    print(f"mean |exx| {exx:.3f} 1/s, mean |vorticity| {vorticity:.3f} 1/s")
    assert exx < 1 and vorticity < 2
    # Physical coordinates: metres from the origin at pixel (0, 0), y up.
    np.testing.assert_allclose(r["x_m"], r["x"] * SCALE * 1e-3, rtol=1e-12)
    np.testing.assert_allclose(r["y_m"], -r["y"] * SCALE * 1e-3, rtol=1e-12)

    # The file reads back as the program's own: the same numbers through the reader.
    d = grainflow.read_dic(tmp_path / "py.h5")
    assert d["complete"] and len(d["time"]) == n
    assert d["camera"]["fps"] == FPS and d["camera"]["scale"] == pytest.approx(SCALE * 1e-3)
    np.testing.assert_allclose(d["fields"]["vx"], r["vx"], rtol=1e-6, atol=1e-9)
    np.testing.assert_array_equal(d["fields"]["status"], r["status"])
    # plot and export take it.
    run("plot", tmp_path / "py.h5", "--stage", "2", "-o", tmp_path / "stage.png")
    assert (tmp_path / "stage.png").stat().st_size > 1000
    run("export", tmp_path / "py.h5", "-o", tmp_path / "py.csv")
    with open(tmp_path / "py.csv") as f:
        rows = list(csv.reader(f))
    header = [h.strip() for h in rows[0]]
    assert "vx [m/s]" in header and "time [s]" in header
    vx = np.array([float(row[header.index("vx [m/s]")]) for row in rows[1:]])
    assert np.nanmedian(vx) == pytest.approx(UX * per_px, abs=0.002 * per_px)


def test_unscaled_series_says_px_and_frames(series):
    r = grainflow.correlate_series(series[:3], facet=32, step=32)
    assert r["units"]["vx"] == "px/frame" and r["units"]["time"] == "frame"
    assert r["fps"] is None and r["metres_per_px"] is None
    du, _ = valid_errors(r, "vx", UX)
    assert abs(du.mean()) < 0.01


def read_pgm(path):
    """An 8-bit binary PGM (P5), the format `render` writes for .pgm names."""
    data = path.read_bytes()
    fields, at = [], 0
    while len(fields) < 4:
        while data[at:at + 1].isspace():
            at += 1
        if data[at:at + 1] == b"#":
            at = data.index(b"\n", at) + 1
            continue
        end = at
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[at:end])
        at = end
    assert fields[0] == b"P5" and int(fields[3]) == 255
    width, height = int(fields[1]), int(fields[2])
    return np.frombuffer(data[at + 1:at + 1 + width * height], np.uint8).reshape(height, width)


def test_same_as_the_program_and_compared_with_the_simulation(tmp_path):
    run("simulate", "-q", *COLUMN, "--time.end", "0.03", "--output.snapshot_interval", "0.005",
        "--output.file", tmp_path / "sim.h5")
    run("render", "-q", tmp_path / "sim.h5", "--camera.width", "192", "--camera.height", "128",
        *CAMERA, "--time.start", "0.01", "-n", "6", "-o", tmp_path / "f_%02d.pgm",
        "--truth", tmp_path / "truth.h5")
    frames = [read_pgm(tmp_path / f"f_{k:02d}.pgm") for k in range(6)]
    r = grainflow.correlate_series(frames, fps=1000, scale=0.25, origin=(8, 124), y_axis="up",
                                   start_time=0.01, facet=24, step=12,
                                   output=tmp_path / "py.h5")
    run("correlate", "-q", *CAMERA, "--camera.y_axis", "up", "--camera.start_time", "0.01",
        "--facet", "24", "--step", "12", "--images", tmp_path / "f_%02d.pgm",
        "-o", tmp_path / "cli.h5")
    cli = grainflow.read_dic(tmp_path / "cli.h5")
    np.testing.assert_allclose(r["time"], cli["time"], atol=1e-12)
    same = (r["status"] == 0) & (cli["fields"]["status"] == 0)
    agree = (r["status"] == cli["fields"]["status"]).mean()
    diff = np.abs(r["u"] - cli["fields"]["u"])[same]
    print(f"status agrees on {agree:.4f} of the facets; max |u_py - u_cli| {diff.max():.2e} px")
    # One engine: the same numbers up to FFTW's plans (up to about 1e-5 px between
    # processes that share no wisdom; 1e-8 px measured).
    assert agree > 0.99 and diff.max() < 1e-4
    np.testing.assert_allclose(r["vy"][same], cli["fields"]["vy"][same], atol=1e-4 * 0.25)
    # compare reads the file: the metrics of the program's own file, to the same tolerance.
    for name in ("py", "cli"):
        run("compare", "-q", "--dic", tmp_path / f"{name}.h5", "--sph", tmp_path / "sim.h5",
            "-o", tmp_path / f"cmp_{name}.h5")
    py = grainflow.read_compare(tmp_path / "cmp_py.h5")
    cl = grainflow.read_compare(tmp_path / "cmp_cli.h5")
    rmse = py["metric_columns"].index("rmse")
    rmse_py, rmse_cli = py["metrics"]["vy"][:, rmse], cl["metrics"]["vy"][:, rmse]
    print(f"vy RMSE against SPH: {np.round(rmse_py, 5)} (Python) {np.round(rmse_cli, 5)} (program)")
    np.testing.assert_allclose(rmse_py, rmse_cli, atol=1e-5)
    assert np.all(rmse_py < 0.02)


def test_bad_arguments(series):
    with pytest.raises(ValueError, match="frames: expected a 3-D array"):
        grainflow.correlate_series(series[0])
    with pytest.raises(ValueError, match="at least 2 frames"):
        grainflow.correlate_series(series[:1])
    with pytest.raises(ValueError, match="fps must be positive"):
        grainflow.correlate_series(series, fps=-1)
    with pytest.raises(ValueError, match=r"frames\[1\] is 10 x 10"):
        grainflow.correlate_series([series[0], series[1][:10, :10]])
    with pytest.raises(ValueError, match="y_axis"):
        grainflow.correlate_series(series, y_axis="sideways")
    with pytest.raises(ValueError, match="correlate_series: facet"):
        grainflow.correlate_series(series, facet=0)
