"""`grainflow export` to VTK opened with ParaView's own PVD reader, value for value.

Usage: export_readers_test.py GRAINFLOW SCRATCH_DIR

Correlates a small synthetic translation, exports it as one long CSV file and as a .pvd
collection, loads the collection with ParaView (PVDReader, which opens each .vtu with
vtkXMLUnstructuredGridReader) and checks at every time step: the time, one point per
CSV row, a quad cell between every four neighbouring facets, the point coordinates,
the velocity and displacement vectors (3 components) and every scalar equal to the CSV
columns to 1e-9 (NaN where the CSV has NaN).

Exits 77 (CTest SKIP_RETURN_CODE) when ParaView's Python modules are not installed.
"""

import csv
import math
import os
import shutil
import subprocess
import sys

SKIP = 77


def run(grainflow, *args):
    result = subprocess.run([grainflow, *args], capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit("grainflow %s failed (%d):\n%s%s" % (" ".join(args), result.returncode,
                                                      result.stdout, result.stderr))


def same(a, b, reference):
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= 1e-9 * max(abs(b), reference)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    try:
        from paraview import simple, servermanager
    except ImportError as error:
        print("skipped: no ParaView Python modules (%s)" % error)
        return SKIP
    grainflow, scratch = sys.argv[1], sys.argv[2]
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    images = os.path.join(scratch, "f_%02d.png")
    result = os.path.join(scratch, "run.h5")
    run(grainflow, "synth", "-q", "--motion", "translation", "--ux", "0.4", "--uy", "-0.2",
        "--frames", "4", "--image.width", "128", "--image.height", "96", "-o", images,
        "--truth", os.path.join(scratch, "truth.h5"))
    run(grainflow, "correlate", "-q", "--images", images, "--facet", "32", "--step", "16",
        "--fps", "1000", "--scale", "0.1", "--camera.y_axis", "up", "-o", result)
    table = os.path.join(scratch, "run.csv")
    pvd = os.path.join(scratch, "vtk", "run.pvd")
    run(grainflow, "export", "-q", result, "-o", table)
    run(grainflow, "export", "-q", result, "-o", pvd)

    with open(table, newline="") as f:
        rows = list(csv.reader(f, skipinitialspace=True))
    names = [h.split(" [")[0] for h in rows[0]]
    stages = {}
    for row in rows[1:]:
        values = dict(zip(names, (float(v) for v in row)))
        stages.setdefault(int(values["stage"]), []).append(values)

    reader = simple.PVDReader(FileName=pvd)
    times = list(reader.TimestepValues)
    failures = []
    if len(times) != len(stages):
        failures.append("%d time steps, %d stages in the CSV" % (len(times), len(stages)))
    checked = 0
    for stage, t in zip(sorted(stages), times):
        expected = stages[stage]
        if not same(t, expected[0]["time"], 1e-12):
            failures.append("stage %d: time %r, CSV %r" % (stage, t, expected[0]["time"]))
        reader.UpdatePipeline(t)
        data = servermanager.Fetch(reader)
        if data.GetNumberOfPoints() != len(expected):
            failures.append("stage %d: %d points, %d CSV rows" %
                            (stage, data.GetNumberOfPoints(), len(expected)))
            continue
        xs = sorted({round(r["x"], 12) for r in expected})
        ys = sorted({round(r["y"], 12) for r in expected})
        if data.GetNumberOfCells() != (len(xs) - 1) * (len(ys) - 1):
            failures.append("stage %d: %d cells for a %dx%d grid" %
                            (stage, data.GetNumberOfCells(), len(xs), len(ys)))
        point_data = data.GetPointData()
        reference = {n: max([abs(r[n]) for r in expected if not math.isnan(r[n])] + [1e-30])
                     for n in names}
        pairs = [("velocity", 0, "vx"), ("velocity", 1, "vy"), ("displacement", 0, "u"),
                 ("displacement", 1, "v")]
        for n in names:
            if n not in ("stage", "time", "x", "y", "u", "v", "vx", "vy"):
                pairs.append((n, 0, n))
        for array_name, component, column in pairs:
            array = point_data.GetArray(array_name)
            if array is None:
                failures.append("stage %d: no point array %s" % (stage, array_name))
                continue
            if array_name in ("velocity", "displacement") and array.GetNumberOfComponents() != 3:
                failures.append("%s has %d components" % (array_name,
                                                          array.GetNumberOfComponents()))
            for i, row in enumerate(expected):
                got = array.GetComponent(i, component)
                if not same(got, row[column], reference[column]):
                    failures.append("stage %d point %d: %s %r, CSV %r" %
                                    (stage, i, column, got, row[column]))
                checked += 1
        for i, row in enumerate(expected):
            x, y, z = data.GetPoint(i)
            if not (same(x, row["x"], reference["x"]) and same(y, row["y"], reference["y"])
                    and z == 0):
                failures.append("stage %d point %d at (%r, %r, %r), CSV (%r, %r)" %
                                (stage, i, x, y, z, row["x"], row["y"]))
    for failure in failures[:20]:
        print("FAIL:", failure)
    if failures:
        return 1
    print("ParaView's PVDReader: %d time steps, %d values equal to the CSV export" %
          (len(times), checked))
    return 0


if __name__ == "__main__":
    sys.exit(main())
