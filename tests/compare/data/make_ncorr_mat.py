#!/usr/bin/python3
"""Writes the Ncorr-style MAT files that external_data_test reads (run once; the files are
committed). They are made with SciPy's MAT writer, which shares nothing with the reader
(libmatio), and lay out data_dic_save as Ncorr's "save data" does: displacements, a struct
array of one element per current image with plot_u_ref_formatted, plot_v_ref_formatted
and roi_ref_formatted (here a struct holding its mask; Ncorr saves a class object), beside
the "dic" and "cur" plots; dispinfo with type, radius, spacing, pixtounits and units.

The plots are 9 rows x 11 columns, spacing 3 (a point every 4 px: x = 0..40, y = 0..32 px
in the reference image). Image k (k = 1, 2, 3) is displaced from the reference by
u = k (0.8 + 0.01 y), v = k (-0.3 + 0.004 x) px; Ncorr stores them times pixtounits.
ncorr_series.mat: pixtounits 0.05, units "mm"; column 0 is outside the region of interest
(mask 0, displacements 0) and the point at row 4, column 5 leaves it at image 2.
ncorr_object_roi.mat: pixtounits 1, units "pixels", the same motion, roi_ref_formatted a
value libmatio cannot read as a struct (as Ncorr's class object), so the zero
displacements mark the region: column 0 holds zeros, everything else moves.
"""
import numpy as np
import scipy.io

rows, cols, spacing = 9, 11, 3
x, y = np.meshgrid(np.arange(cols) * (spacing + 1.0), np.arange(rows) * (spacing + 1.0))
fields = ["plot_u_dic", "plot_v_dic", "plot_corrcoef_dic", "roi_dic", "plot_u_ref_formatted",
          "plot_v_ref_formatted", "roi_ref_formatted", "plot_u_cur_formatted",
          "plot_v_cur_formatted", "roi_cur_formatted"]


def analysis(pixtounits, units, readable_roi):
    disp = np.empty((1, 3), dtype=[(f, object) for f in fields])
    for k in range(1, 4):
        u = k * (0.8 + 0.01 * y)
        v = k * (-0.3 + 0.004 * x)
        mask = np.ones((rows, cols), dtype=bool)
        mask[:, 0] = False
        if k == 2 and readable_roi:
            mask[4, 5] = False
        u[~mask] = 0.0
        v[~mask] = 0.0
        e = disp[0, k - 1]
        for f in fields:
            e[f] = np.zeros((0, 0))
        e["plot_u_ref_formatted"] = u * pixtounits
        e["plot_v_ref_formatted"] = v * pixtounits
        e["plot_u_cur_formatted"] = -u * pixtounits
        e["plot_v_cur_formatted"] = -v * pixtounits
        e["roi_ref_formatted"] = {"mask": mask} if readable_roi else "ncorr_class_roi"
    info = {"type": "regular", "radius": 10.0, "spacing": float(spacing),
            "cutoff_diffnorm": 1e-6, "cutoff_iteration": 50.0, "total_threads": 1.0,
            "pixtounits": pixtounits, "units": units, "cutoff_corrcoef": 0.5, "lenscoef": 0.0}
    return {"data_dic_save": {"displacements": disp, "dispinfo": info,
                              "strains": np.zeros((0, 0)), "straininfo": np.zeros((0, 0))}}


scipy.io.savemat("ncorr_series.mat", analysis(0.05, "mm", True), do_compression=True)
scipy.io.savemat("ncorr_object_roi.mat", analysis(1.0, "pixels", False), do_compression=False)
