"""Every kind of .xmf sidecar grainflow writes, opened with ParaView's XDMF readers.

Usage: xdmf_readers_test.py GRAINFLOW SCRATCH_DIR

Generates small files of each kind with the program itself (synth truth, Eulerian and
Lagrangian DIC with seeded generations, SPH in 2-D and in 3-D with a moving wall,
compare), then loads each with every XDMF reader available (ParaView: XDMFReader (legacy), Xdmf3ReaderS, Xdmf3ReaderT; or VTK's
vtkXdmfReader / vtkXdmf3Reader) and checks, at the first and last time step: points > 0,
every array one tuple per point, vectors 3 components, geometry in metres (its extent
matches the HDF5 file's scale), NaN exactly where a DIC facet is not valid, and the
SPH walls as a block of cells.

Exits 77 (CTest SKIP_RETURN_CODE) when no XDMF reader is installed.
"""

import math
import os
import shutil
import subprocess
import sys

SKIP = 77


def load_readers():
    """[(name, factory(path) -> (update(t), output() -> vtkDataObject, times))]"""
    readers = []
    try:
        from paraview import simple, servermanager

        def make(proxy_name):
            def open_file(path):
                if proxy_name == "XDMFReader":
                    proxy = simple.XDMFReader(FileNames=[path])
                else:
                    proxy = getattr(simple, proxy_name)(FileName=path)
                times = list(getattr(proxy, "TimestepValues", []) or [])

                def fetch(t):
                    proxy.UpdatePipeline(t)
                    return servermanager.Fetch(proxy)

                return fetch, times

            return open_file

        for name in ("XDMFReader", "Xdmf3ReaderS", "Xdmf3ReaderT"):
            if hasattr(simple, name):
                readers.append((name, make(name)))
        if readers:
            return readers
    except ImportError:
        pass
    try:
        from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as sddp
    except ImportError:
        return readers
    classes = []
    try:
        from vtkmodules.vtkIOXdmf2 import vtkXdmfReader

        classes.append(("vtkXdmfReader", vtkXdmfReader))
    except ImportError:
        pass
    try:
        from vtkmodules.vtkIOXdmf3 import vtkXdmf3Reader

        classes.append(("vtkXdmf3Reader", vtkXdmf3Reader))
    except ImportError:
        pass
    for name, cls in classes:

        def open_file(path, cls=cls):
            reader = cls()
            reader.SetFileName(path)
            reader.UpdateInformation()
            info = reader.GetOutputInformation(0)
            times = list(info.Get(sddp.TIME_STEPS()) or [])

            def fetch(t):
                reader.UpdateTimeStep(t)
                return reader.GetOutputDataObject(0)

            return fetch, times

        readers.append((name, open_file))
    return readers


def leaves(data):
    """The datasets with points in a (possibly composite) data object."""
    if data is None:
        return []
    if data.IsA("vtkCompositeDataSet"):
        out = []
        it = data.NewIterator()
        it.InitTraversal()
        while not it.IsDoneWithTraversal():
            out.append(it.GetCurrentDataObject())
            it.GoToNextItem()
        return out
    return [data]


def run(cmd):
    result = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if result.returncode != 0:
        sys.exit("command failed (%d): %s\n%s" % (result.returncode, " ".join(cmd), result.stdout))


def generate(grainflow, d):
    """The files, by kind: {kind: (xmf path, expected geometry extent [m] or None)}."""
    run([grainflow, "synth", "-q", "--image.width", "96", "--image.height", "64", "-n", "3",
         "--output.truth_per_pixel", "true", "--motion.ux", "0.4", "--camera.scale", "0.5",
         "-o", os.path.join(d, "s_%02d.png"), "--truth", os.path.join(d, "truth.h5")])
    series = os.path.join(d, "f_%02d.png")
    run([grainflow, "synth", "-q", "--image.width", "192", "--image.height", "160", "-n", "8",
         "--motion.ux", "0.6", "--motion.uy", "-0.3", "-o", series,
         "--truth", os.path.join(d, "t.h5")])
    # Half the image outside the region of interest: masked facets, which must read NaN.
    run([grainflow, "correlate", "-q", "--images", series, "--facet", "24", "--step", "12",
         "--fps", "100", "--scale", "0.5", "--roi.rect", "0,0,110,160",
         "-o", os.path.join(d, "dic.h5")])
    run([grainflow, "correlate", "-q", "--mode", "lagrangian", "--images", series, "--facet",
         "17", "--step", "6", "--fps", "100", "--scale", "0.5", "--tracking.seed", "true",
         "--tracking.seed_every", "2", "--tracking.seed_gap", "0.5",
         "--tracking.seed_min_facets", "2", "-o", os.path.join(d, "track.h5")])
    run([grainflow, "simulate", "-q", "--scenario.type", "column_collapse", "--column.width",
         "0.02", "--column.height", "0.02", "--column.floor_length", "0.06",
         "--material.density", "1540", "--material.bulk_modulus", "15e6",
         "--material.shear_modulus", "7e6", "--material.friction_angle", "30",
         "--particles.spacing", "0.002", "--material.stiffness_scale", "0.01", "--time.end",
         "0.02", "--output.snapshot_interval", "0.005", "--output.file",
         os.path.join(d, "sim.h5")])
    # 3-D with a wall that moves: its surface is written per snapshot.
    with open(os.path.join(d, "rig3d.toml"), "w") as f:
        f.write("""[scenario]
type = "custom"
geometry = "3d"
[particles]
spacing = 0.005
[material]
density = 1540.0
bulk_modulus = 15e6
shear_modulus = 7e6
friction_angle = 30.0
stiffness_scale = 0.01
[time]
end = 0.02
[output]
snapshot_interval = 0.01
[rig]
domain = [-0.05, 0.15, -0.05, 0.1]
domain_z = [-0.05, 0.07]
[[rig.walls]]
shape = "box"
min = [0.0, 0.0, 0.0]
max = [0.1, 0.2, 0.02]
[[rig.walls]]
shape = "plane"
point = [0.06, 0.0, 0.0]
normal = [-1.0, 0.0, 0.0]
direction = [1.0, 0.0, 0.0]
pass_start = [0.0]
pass_distance = [0.02]
pass_speed = [0.5]
pass_acceleration = [50.0]
[[rig.blocks]]
cuboid = [0.0, 0.0, 0.0, 0.05, 0.03, 0.02]
""")
    run([grainflow, "simulate", "-q", "--config", os.path.join(d, "rig3d.toml"), "-o",
         os.path.join(d, "sim3d.h5")])
    camera = ["--scale", "0.25", "--camera.origin", "8,124", "--fps", "1000"]
    run([grainflow, "render", "-q", os.path.join(d, "sim.h5"), "--camera.width", "128",
         "--camera.height", "128", *camera, "--time.start", "0.005", "-n", "4", "-o",
         os.path.join(d, "r_%02d.png"), "--truth", os.path.join(d, "rtruth.h5")])
    run([grainflow, "correlate", "-q", "--images", os.path.join(d, "r_%02d.png"), "--facet", "24",
         "--step", "12", *camera, "--camera.y_axis", "up", "--camera.start_time", "0.005", "-o",
         os.path.join(d, "rdic.h5")])
    run([grainflow, "compare", "-q", "--dic", os.path.join(d, "rdic.h5"), "--sph",
         os.path.join(d, "sim.h5"), "-o", os.path.join(d, "cmp.h5")])
    # A tracking result compared on its moving points: a geometry per stage.
    run([grainflow, "correlate", "-q", "--mode", "lagrangian", "--images",
         os.path.join(d, "r_%02d.png"), "--facet", "24", "--step", "12", *camera,
         "--camera.y_axis", "up", "--camera.start_time", "0.005", "-o", os.path.join(d, "rtrack.h5")])
    run([grainflow, "compare", "-q", "--dic", os.path.join(d, "rtrack.h5"), "--sph",
         os.path.join(d, "sim.h5"), "-o", os.path.join(d, "cmp_track.h5")])
    return {
        # x extent of the geometry [m]: (columns - 1) * scale
        "synth": (os.path.join(d, "truth.xmf"), 95 * 0.5e-3),
        "dic": (os.path.join(d, "dic.xmf"), None),
        "lagrangian": (os.path.join(d, "track.xmf"), None),
        "sph": (os.path.join(d, "sim.xmf"), None),
        "sph3d": (os.path.join(d, "sim3d.xmf"), None),
        "compare": (os.path.join(d, "cmp.xmf"), None),
        "compare_lagrangian": (os.path.join(d, "cmp_track.xmf"), None),
    }


def check_dataset(kind, reader, t, ds, problems):
    n = ds.GetNumberOfPoints()
    where = "%s %s t=%g" % (kind, reader, t)
    if n == 0:
        problems.append(where + ": 0 points")
        return 0
    pd = ds.GetPointData()
    arrays = {}
    for k in range(pd.GetNumberOfArrays()):
        a = pd.GetArray(k)
        if a is None:
            continue
        arrays[a.GetName()] = a
        if a.GetNumberOfTuples() != n:
            problems.append("%s: %s has %d tuples for %d points"
                            % (where, a.GetName(), a.GetNumberOfTuples(), n))
        if a.GetNumberOfComponents() not in (1, 3):
            problems.append("%s: %s has %d components" % (where, a.GetName(),
                                                            a.GetNumberOfComponents()))
    vectors = [name for name, a in arrays.items() if a.GetNumberOfComponents() == 3]
    if not vectors:
        problems.append(where + ": no vector array" if kind != "synth" else "")
    status = arrays.get("status")
    if kind == "dic" and status is not None and "velocity" in arrays:
        v = arrays["velocity"]
        invalid = nan_invalid = valid = nan_valid = 0
        for i in range(n):
            s = int(status.GetTuple1(i))
            is_nan = any(math.isnan(c) for c in v.GetTuple3(i))
            if s in (0, 5):
                valid += 1
                nan_valid += is_nan
            else:
                invalid += 1
                nan_invalid += is_nan
        print("  %s: %d points, %d valid (%d NaN), %d not valid (%d NaN)"
              % (where, n, valid, nan_valid, invalid, nan_invalid))
        if invalid == 0 or valid == 0:
            problems.append(where + ": expected both valid and masked facets")
        if nan_invalid != invalid or nan_valid != 0:
            problems.append(where + ": NaN does not mark exactly the invalid facets")
    return n


def check_file(reader_name, kind, path, extent):
    """One reader on one file, in a process of its own (a reader may crash)."""
    readers = dict(load_readers())
    fetch, times = readers[reader_name](path)
    problems = []
    if len(times) < 2:
        problems.append("%s %s: %d time steps" % (kind, reader_name, len(times)))
    for t in (times[0], times[-1]) if times else ():
        total = 0
        x_min, x_max = math.inf, -math.inf
        wall_cells = 0
        for ds in leaves(fetch(t)):
            if ds.GetPointData().GetArray("wall") is not None:
                wall_cells += ds.GetNumberOfCells()
            if ds.GetNumberOfPoints() > 0:
                b = ds.GetBounds()
                x_min, x_max = min(x_min, b[0]), max(x_max, b[1])
            total += check_dataset(kind, reader_name, t, ds, problems)
            if extent is not None:
                b = ds.GetBounds()
                if abs((b[1] - b[0]) - extent) > 1e-9:
                    problems.append("%s %s: x extent %g, expected %g m"
                                    % (kind, reader_name, b[1] - b[0], extent))
        print("  %s %s t=%g: %d points, %d time steps" % (kind, reader_name, t, total, len(times)))
        # 192 x 160 px at 0.5 mm/px, 128 px at 0.25 mm/px, a 60 mm floor: metres, not pixels.
        if total > 0 and not 0.005 < x_max - x_min < 0.2:
            problems.append("%s %s t=%g: geometry x extent %g is not in metres"
                            % (kind, reader_name, t, x_max - x_min))
        if total == 0:
            problems.append("%s %s t=%g: 0 points" % (kind, reader_name, t))
        # The walls: a block of segments (2-D) or triangles (3-D) beside the particles.
        if kind.startswith("sph") and wall_cells == 0:
            problems.append("%s %s t=%g: no wall cells" % (kind, reader_name, t))
    problems = [p for p in problems if p]
    for p in problems:
        print("FAIL:", p)
    return 1 if problems else 0


def main():
    if len(sys.argv) == 6 and sys.argv[1] == "--check":
        extent = None if sys.argv[5] == "-" else float(sys.argv[5])
        return check_file(sys.argv[2], sys.argv[3], sys.argv[4], extent)
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    readers = load_readers()
    if not readers:
        print("SKIP: no XDMF reader (install python3-paraview, or VTK with IOXdmf2/IOXdmf3)")
        return SKIP
    print("readers:", ", ".join(name for name, _ in readers))
    grainflow, d = os.path.abspath(sys.argv[1]), sys.argv[2]
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    files = generate(grainflow, d)
    failed = 0
    for kind, (path, extent) in files.items():
        for name, _ in readers:
            child = subprocess.run(
                [sys.executable, os.path.abspath(__file__), "--check", name, kind, path,
                 "-" if extent is None else repr(extent)],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            out = child.stdout
            sys.stdout.write(out)
            # VTK reports reader trouble as "ERROR: ..." / "Warning: ..." lines, HDF5 as
            # "HDF5-DIAG".
            noisy = [line for line in out.splitlines()
                     if "ERROR" in line or "Warning" in line or "HDF5-DIAG" in line]
            if child.returncode != 0 or noisy:
                failed += 1
                print("FAIL: %s with %s: exit %d%s" % (kind, name, child.returncode,
                                                       ", messages: " + noisy[0] if noisy else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
