"""Synthesise a speckle pair with a known subpixel shift, correlate it with the grainflow
engine and print the measurement error; then a series of known constant velocity through
the engine's Eulerian series path, with a frame rate and a scale, in m/s.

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

# Six frames moving 0.6 px/frame right and 0.25 px/frame up, filmed at 2000 fps with
# 0.05 mm/px: vx = 0.6 * 0.05e-3 * 2000 = 0.06 m/s, vy = 0.025 m/s (y up).
frames = grainflow.synthesise(frames=6, width=256, height=192, ux=0.6, uy=-0.25,
                              noise=0.01)["images"]
run = grainflow.correlate_series(frames, fps=2000, scale=0.05, y_axis="up", facet=32, step=16)
valid = run["status"] == 0
dvx = run["vx"][valid] - 0.06
dvy = run["vy"][valid] - 0.025
print(f"series: {len(run['time'])} pairs at t = {run['time'][0] * 1e3:.2f} to "
      f"{run['time'][-1] * 1e3:.2f} ms, velocities in {run['units']['vx']}")
print(f"vx: bias {dvx.mean():+.6f} m/s, scatter {dvx.std():.6f} m/s")
print(f"vy: bias {dvy.mean():+.6f} m/s, scatter {dvy.std():.6f} m/s")
