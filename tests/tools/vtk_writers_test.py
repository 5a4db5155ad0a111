"""VTK's own XML writers against grainflow's reader of other solvers' snapshots.

Usage: vtk_writers_test.py GRAINFLOW SCRATCH_DIR

compare/src/vtk_xml.cpp reads the VTK XML format from its documentation, not through
VTK. Here VTK itself (ParaView's or Debian's Python VTK) writes the same particles, a
2-D lattice with a linear velocity field, in every mode its writers have: PolyData and
UnstructuredGrid; ascii, inline binary and appended data, raw or base64; no compression
or zlib; UInt32 or UInt64 headers; Float32 or Float64. Each series, listed by a .pvd, is
compared with a Tecplot vector field of the same flow plus 0.01 m/s in x; `compare` must
report that offset in every mode.

Exits 77 (CTest SKIP_RETURN_CODE) when VTK's Python modules are not installed.
"""

import json
import os
import shutil
import subprocess
import sys

SKIP = 77
OFFSET = 0.01  # m/s, added to the measured vx
DP = 1e-3  # m


def flow(x, y, t):
    return 0.1 + 0.5 * y + 2.0 * t, -0.2 + 0.3 * x + 0.4 * y


def main():
    try:
        from vtkmodules.vtkCommonCore import (vtkDoubleArray, vtkFloatArray, vtkIdTypeArray,
                                              vtkPoints)
        from vtkmodules.vtkCommonDataModel import (VTK_VERTEX, vtkCellArray, vtkPolyData,
                                                   vtkUnstructuredGrid)
        from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter, vtkXMLUnstructuredGridWriter
    except ImportError:
        print("no VTK Python modules: skipped")
        return SKIP
    grainflow, scratch = sys.argv[1], sys.argv[2]
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)

    def particles(t, kind, float64):
        points = vtkPoints()
        points.SetDataTypeToDouble() if float64 else points.SetDataTypeToFloat()
        vel = vtkDoubleArray() if float64 else vtkFloatArray()
        vel.SetName("Velocity")
        vel.SetNumberOfComponents(3)
        ids = vtkIdTypeArray()
        ids.SetName("id")
        for k in range(40):
            for i in range(60):
                x, y = (i + 0.5) * DP, (k + 0.5) * DP
                points.InsertNextPoint(x, y, 0.0)
                vx, vy = flow(x, y, t)
                vel.InsertNextTuple3(vx, vy, 0.0)
                ids.InsertNextValue(k * 60 + i)
        data = vtkPolyData() if kind == "vtp" else vtkUnstructuredGrid()
        data.SetPoints(points)
        cells = vtkCellArray()
        for p in range(points.GetNumberOfPoints()):
            cells.InsertNextCell(1)
            cells.InsertCellPoint(p)
        if kind == "vtp":
            data.SetVerts(cells)
        else:
            data.SetCells(VTK_VERTEX, cells)
        data.GetPointData().AddArray(vel)
        data.GetPointData().AddArray(ids)
        return data

    # The measured field: 11 x 6 vectors, x and y in mm, y up, one file for t = 0.005 s.
    with open(os.path.join(scratch, "field.dat"), "w") as out:
        out.write('TITLE = "B00001"\nVARIABLES = "x [mm]", "y [mm]", "Vx [m/s]", "Vy [m/s]"\n'
                  'ZONE T="Frame 0", I=11, J=6, F=POINT\n')
        for j in range(6):
            for i in range(11):
                x, y = 10.0 + 4.0 * i, 30.0 - 4.0 * j
                vx, vy = flow(x * 1e-3, y * 1e-3, 0.005)
                out.write("%r %r %.17g %.17g\n" % (x, y, vx + OFFSET, vy))

    failures = 0
    modes = []
    for kind in ("vtp", "vtu"):
        for mode in ("ascii", "binary", "appended-raw", "appended-base64"):
            for compressed in (False, True):
                if mode == "ascii" and compressed:
                    continue
                for header64 in (False, True):
                    modes.append((kind, mode, compressed, header64, header64))
    for kind, mode, compressed, header64, float64 in modes:
        name = "%s_%s_%s_%s" % (kind, mode, "zlib" if compressed else "none",
                                "u64" if header64 else "u32")
        folder = os.path.join(scratch, name)
        os.makedirs(folder)
        with open(os.path.join(folder, "run.pvd"), "w") as pvd:
            pvd.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
                      '<Collection>\n')
            for k, t in enumerate((0.0, 0.01)):
                writer = vtkXMLPolyDataWriter() if kind == "vtp" else vtkXMLUnstructuredGridWriter()
                file = "part_%d.%s" % (k, kind)
                writer.SetFileName(os.path.join(folder, file))
                writer.SetInputData(particles(t, kind, float64))
                if mode == "ascii":
                    writer.SetDataModeToAscii()
                elif mode == "binary":
                    writer.SetDataModeToBinary()
                else:
                    writer.SetDataModeToAppended()
                    writer.SetEncodeAppendedData(mode == "appended-base64")
                if compressed:
                    writer.SetCompressorTypeToZLib()
                else:
                    writer.SetCompressorTypeToNone()
                if header64:
                    writer.SetHeaderTypeToUInt64()
                else:
                    writer.SetHeaderTypeToUInt32()
                if not writer.Write():
                    print("%s: VTK could not write it" % name)
                    return 1
                pvd.write('<DataSet timestep="%r" group="" part="0" file="%s"/>\n' % (t, file))
            pvd.write("</Collection>\n</VTKFile>\n")
        cmp = os.path.join(folder, "cmp.h5")
        run = subprocess.run(
            [grainflow, "compare", "-q", "--dic", os.path.join(scratch, "field.dat"),
             "--dic.y_axis", "up", "--dic.times", "0.005", "--sph",
             os.path.join(folder, "run.pvd"), "--sph.spacing", str(DP), "-o", cmp],
            capture_output=True, text=True)
        if run.returncode != 0:
            print("%s: compare failed (%d): %s" % (name, run.returncode, run.stdout + run.stderr))
            failures += 1
            continue
        with open(os.path.join(folder, "cmp.json")) as f:
            stage = json.load(f)["per_stage"][0]
        bias, vy_rmse, count = stage["vx"]["bias"], stage["vy"]["rmse"], stage["vx"]["count"]
        ok = abs(bias - OFFSET) < 2e-6 and vy_rmse < 2e-6 and count == 66
        print("%-32s vx bias %.9f m/s, vy RMSE %.2g m/s, %d vectors: %s" %
              (name, bias, vy_rmse, count, "ok" if ok else "WRONG"))
        failures += 0 if ok else 1
    print("%d of %d modes read right" % (len(modes) - failures, len(modes)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
