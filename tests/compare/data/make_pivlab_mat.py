#!/usr/bin/python3
"""Writes the PIVlab-style MAT files that external_data_test reads (run once; the files
are committed). They are made with SciPy's MAT writer, which shares nothing with the
reader (libmatio), and lay out their variables as PIVlab's "save all frames as MAT"
export does: per frame a cell of x, y (meshgrids), u_original, v_original,
typevector_original, u_filtered, v_filtered, typevector_filtered, u_smoothed,
v_smoothed (empty where not computed); calxy, calu, calv, units and information.

Field of frame k (k = 0, 1, 2), in px and px/frame on a 10 x 8 grid, x = 16..160,
y = 12..96 (image axes, y down): u = (k + 1) (0.5 + 0.01 x), v = -0.2 + 0.002 y.
u_original is 5 px off at row 2, column 3 (an outlier); u_filtered has it at NaN with
typevector_filtered 2; the vector at row 0, column 0 is masked (typevector 0, NaN).
pivlab_calibrated.mat holds one frame (matrices, not cells, as PIVlab saves the current
frame) in m and m/s: x, y times 1e-4 m/px, velocities times 1e-4 * 500 (500 frames/s).
"""
import numpy as np
import scipy.io

x1 = np.arange(16.0, 161.0, 16.0)
y1 = np.arange(12.0, 97.0, 12.0)
x, y = np.meshgrid(x1, y1)


def frame(k):
    u = (k + 1) * (0.5 + 0.01 * x)
    v = -0.2 + 0.002 * y
    u_orig, v_orig = u.copy(), v.copy()
    u_orig[2, 3] += 5.0
    type_orig = np.ones_like(u)
    type_orig[0, 0] = 0
    u_orig[0, 0] = v_orig[0, 0] = np.nan
    u_filt, v_filt = u_orig.copy(), v_orig.copy()
    type_filt = type_orig.copy()
    u_filt[2, 3] = v_filt[2, 3] = np.nan
    type_filt[2, 3] = 2
    return u_orig, v_orig, type_orig, u_filt, v_filt, type_filt


def cells(items):
    out = np.empty((len(items), 1), dtype=object)
    for i, item in enumerate(items):
        out[i, 0] = item
    return out


frames = [frame(k) for k in range(3)]
information = cells(["The first dimension of the variables is the frame number.",
                     "Typevector is 0 for masked vector, 1 for regular vector, 2 for filtered vector"])
series = {
    "x": cells([x] * 3), "y": cells([y] * 3),
    "u_original": cells([f[0] for f in frames]), "v_original": cells([f[1] for f in frames]),
    "typevector_original": cells([f[2] for f in frames]),
    "u_filtered": cells([f[3] for f in frames]), "v_filtered": cells([f[4] for f in frames]),
    "typevector_filtered": cells([f[5] for f in frames]),
    "u_smoothed": cells([np.zeros((0, 0))] * 3), "v_smoothed": cells([np.zeros((0, 0))] * 3),
    "calxy": 1.0, "calu": 1.0, "calv": 1.0,
    "units": "[px] respectively [px/frame]", "information": information,
}
scipy.io.savemat("pivlab_series.mat", series, do_compression=True)

scale, fps = 1e-4, 500.0
f = frames[1]
single = {
    "x": x * scale, "y": y * scale,
    "u_original": f[0] * scale * fps, "v_original": f[1] * scale * fps,
    "typevector_original": f[2],
    "u_filtered": f[3] * scale * fps, "v_filtered": f[4] * scale * fps,
    "typevector_filtered": f[5],
    "u_smoothed": np.zeros((0, 0)), "v_smoothed": np.zeros((0, 0)),
    "calxy": scale, "calu": scale * fps, "calv": scale * fps,
    "units": "[m] respectively [m/s]", "information": information,
}
scipy.io.savemat("pivlab_calibrated.mat", single, do_compression=False)
