"""Synthesise a speckle pair with a known subpixel shift, correlate it with the grainflow
engine and print the measurement error.

    PYTHONPATH=build/python /usr/bin/python3 docs/python_example.py
"""
import numpy as np

import grainflow

UX, UY = 0.37, -0.23  # true displacement from frame 0 to frame 1 [px]

series = grainflow.synthesise(frames=2, width=256, height=256, motion="translation",
                              ux=UX, uy=UY, noise=0.01)
reference, target = series["images"]

field = grainflow.correlate(reference, target, facet=31, step=16, refine="icgn",
                            integration_k=1)
valid = field["status"] == 0
du = field["u"][valid] - UX
dv = field["v"][valid] - UY

print(f"{valid.sum()} of {valid.size} facets valid")
print(f"u: bias {du.mean():+.4f} px, scatter {du.std():.4f} px "
      f"(sigma_u says {np.median(field['sigma_u'][valid]):.4f} px)")
print(f"v: bias {dv.mean():+.4f} px, scatter {dv.std():.4f} px "
      f"(sigma_v says {np.median(field['sigma_v'][valid]):.4f} px)")
