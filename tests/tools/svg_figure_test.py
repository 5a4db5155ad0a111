"""Vector figures (SVG, PDF) of `grainflow plot` and `grainflow compare`, read back.

Usage: svg_figure_test.py GRAINFLOW SOURCE_DIR SCRATCH_DIR

Every SVG must parse as XML (Python's xml.etree.ElementTree) and be an <svg> sized in
points; cairo keeps the text's glyphs in <defs>, so the drawing is what lies outside.
  - SPH snapshot: a 0.2 x 0.1 m column at 1 cm spacing (20 x 10 = 200 particles),
    simulated for 20 ms: one filled curve <path> per particle, a stroked one per wall.
  - Line plot of its CSV time series (two columns): no embedded <image>, each series'
    curve a stroked path in its Okabe-Ito colour, plus its legend swatch.
  - DIC stage of a shifted speckle series: one <image> (the camera image under the colour
    map) and the arrows as paths, a 3 pt halo under a 1 pt stroke for each of their
    shaft and head (heads beyond the panel's edge are clipped away by cairo).
  - compare's maps of a small rendered column collapse with --maps.format svg and pdf:
    the page is the PNG map's size in points, nine embedded images (three rows of DIC |
    SPH | difference), six colour bars as gradients; the PDF's page box is the same and
    it holds nine image objects.

Exits 77 (CTest SKIP_RETURN_CODE) when grainflow was built without cairo, after checking
that the refusal names the CMake option GRAINFLOW_CAIRO.
"""

import re
import struct

import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

SKIP = 77
SVG = "{http://www.w3.org/2000/svg}"


def run(*args):
    result = subprocess.run(args, capture_output=True, text=True)
    return result.returncode, result.stdout + result.stderr


def paths_outside_defs(element, in_defs=False):
    for child in element:
        inside = in_defs or child.tag == SVG + "defs"
        if child.tag == SVG + "path" and not inside:
            yield child
        yield from paths_outside_defs(child, inside)


def main():
    grainflow, source, scratch = sys.argv[1:4]
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    run_file = os.path.join(scratch, "column.h5")
    code, output = run(grainflow, "simulate", "-q", "--config",
                       os.path.join(source, "data", "scenarios", "column_collapse.toml"),
                       "--particles.spacing", "0.01", "--time.end", "0.02",
                       "--output.snapshot_interval", "0.01", "-o", run_file)
    if code != 0:
        print(output)
        return 1
    svg = os.path.join(scratch, "speed.svg")
    code, output = run(grainflow, "plot", run_file, "--quantity", "speed", "-o", svg)
    if code == 2 and "cairo" in output:
        if "GRAINFLOW_CAIRO" not in output or os.path.exists(svg):
            print("FAILED: the refusal does not name GRAINFLOW_CAIRO, or left a file: " + output)
            return 1
        # compare refuses vector maps before it reads its inputs (these do not exist).
        maps = os.path.join(scratch, "maps")
        code, refusal = run(grainflow, "compare", "--dic", "none.h5", "--sph", "none.h5", "-o",
                            os.path.join(scratch, "cmp.h5"), "--maps", maps,
                            "--maps.format", "svg")
        if code != 2 or "maps.format" not in refusal or "GRAINFLOW_CAIRO" not in refusal \
                or os.path.exists(maps):
            print("FAILED: compare --maps.format svg without cairo: exit %d, %s"
                  % (code, refusal))
            return 1
        print("skipped: " + output.strip() + "; compare: " + refusal.strip())
        return SKIP
    if code != 0:
        print(output)
        return 1
    root = ET.parse(svg).getroot()
    failures = []
    if root.tag != SVG + "svg":
        failures.append("root element is " + root.tag)
    width, height = root.get("width", ""), root.get("height", "")
    if not (width.endswith("pt") and height.endswith("pt")):
        failures.append("size %s x %s is not in points" % (width, height))
    elif not (400 <= float(width[:-2]) <= 1400 and 200 <= float(height[:-2]) <= 1200):
        failures.append("size %s x %s is not an 800 px panel's figure" % (width, height))
    paths = list(paths_outside_defs(root))
    discs = [p for p in paths if " C " in p.get("d", "") and "fill:rgb" in p.get("style", "")]
    walls = [p for p in paths
             if "stroke-width:2" in p.get("style", "") and "fill:none" in p.get("style", "")]
    if len(discs) != 200:
        failures.append("%d particle discs, expected 200" % len(discs))
    # The column's back wall and floor.
    if len(walls) < 1:
        failures.append("no wall polyline")
    print("snapshot: %s x %s, %d discs, %d wall paths, %d paths outside <defs>"
          % (width, height, len(discs), len(walls), len(paths)))

    failures += line_plot(grainflow, run_file, scratch)
    failures += dic_stage(grainflow, scratch)
    failures += compare_maps(grainflow, scratch)
    for failure in failures:
        print("FAILED: " + failure)
    return 1 if failures else 0


def svg_root(path, failures, what):
    root = ET.parse(path).getroot()
    if root.tag != SVG + "svg":
        failures.append(what + ": root element is " + root.tag)
    return root


def images(root):
    return [e for e in root.iter() if e.tag == SVG + "image"]


def stroked(paths, width):
    return [p for p in paths if "stroke-width:%s;" % width in p.get("style", "") + ";"
            and "fill:none" in p.get("style", "")]


def png_size(path):
    with open(path, "rb") as f:
        header = f.read(24)
    return struct.unpack(">II", header[16:24])


def line_plot(grainflow, run_file, scratch):
    failures = []
    csv = os.path.splitext(run_file)[0] + ".csv"
    svg = os.path.join(scratch, "shape.svg")
    code, output = run(grainflow, "plot", csv, "--series", "runout,height", "-o", svg)
    if code != 0:
        return ["line plot: " + output]
    root = svg_root(svg, failures, "line plot")
    paths = list(paths_outside_defs(root))
    # Okabe & Ito's blue and vermilion, as cairo writes them.
    colours = {"blue": "rgb(0%,44.705882%,69.803922%)",
               "vermilion": "rgb(83.529412%,36.862745%,0%)"}
    for name, colour in colours.items():
        lines = [p for p in stroked(paths, 2) if "stroke:" + colour in p.get("style", "")]
        # The curve (several segments) and the legend's swatch (one).
        curves = [p for p in lines if p.get("d", "").count(" L ") >= 2]
        if len(lines) < 2 or len(curves) != 1:
            failures.append("line plot: %d %s paths, %d of them curves; expected the curve "
                            "and its swatch" % (len(lines), name, len(curves)))
    if images(root):
        failures.append("line plot: %d embedded images, expected none" % len(images(root)))
    print("line plot: %d paths outside <defs>, %d images" % (len(paths), len(images(root))))
    return failures


def dic_stage(grainflow, scratch):
    failures = []
    frames = os.path.join(scratch, "f_%02d.png")
    code, output = run(grainflow, "synth", "-q", "--motion", "translation", "--ux", "1.5",
                       "--uy", "0.5", "--frames", "3", "--image.width", "160",
                       "--image.height", "128", "-o", frames,
                       "--truth", os.path.join(scratch, "truth.h5"))
    if code != 0:
        return ["synth: " + output]
    result = os.path.join(scratch, "dic.h5")
    code, output = run(grainflow, "correlate", "-q", "--images", frames, "--facet", "24",
                       "--step", "8", "--fps", "1000", "--scale", "0.1", "-o", result)
    if code != 0:
        return ["correlate: " + output]
    svg = os.path.join(scratch, "stage.svg")
    png = os.path.join(scratch, "stage.png")
    for out in (svg, png):
        code, output = run(grainflow, "plot", result, "--stage", "1", "-o", out)
        if code != 0:
            return ["plot stage: " + output]
    root = svg_root(svg, failures, "DIC stage")
    if (root.get("width"), root.get("height")) != tuple("%dpt" % v for v in png_size(png)):
        failures.append("DIC stage: %s x %s, the PNG is %d x %d"
                        % ((root.get("width"), root.get("height")) + png_size(png)))
    paths = list(paths_outside_defs(root))
    halos = stroked(paths, 3)
    if len(images(root)) != 1:
        failures.append("DIC stage: %d embedded images, expected 1" % len(images(root)))
    # 17 x 13 facets, an arrow at every 4th in x and y: 5 x 4 = 20 where all are valid,
    # each a shaft (one segment) and a head (two). The heads of the last column's arrows
    # (4 rows) lie beyond the panel's edge, where cairo leaves them out of the file.
    shafts = [p for p in halos if p.get("d", "").count(" L ") == 1]
    heads = [p for p in halos if p.get("d", "").count(" L ") == 2]
    if not 12 <= len(shafts) <= 20 or len(shafts) + len(heads) != len(halos):
        failures.append("DIC stage: %d arrow shafts among %d halo strokes, expected 12 to 20 "
                        "arrows" % (len(shafts), len(halos)))
    if not len(shafts) - 4 <= len(heads) <= len(shafts):
        failures.append("DIC stage: %d arrow heads for %d shafts" % (len(heads), len(shafts)))
    print("DIC stage: %d images, %d arrows, %d heads inside the panel"
          % (len(images(root)), len(shafts), len(heads)))
    return failures


def compare_maps(grainflow, scratch):
    failures = []
    sim = os.path.join(scratch, "collapse.h5")
    code, output = run(grainflow, "simulate", "-q", "--scenario.type", "column_collapse",
                       "--column.width", "0.04", "--column.height", "0.03",
                       "--column.floor_length", "0.12", "--material.density", "1540",
                       "--material.bulk_modulus", "15e6", "--material.shear_modulus", "7e6",
                       "--material.friction_angle", "30", "--particles.spacing", "0.002",
                       "--material.stiffness_scale", "0.01", "--time.end", "0.02",
                       "--output.snapshot_interval", "0.005", "--output.file", sim)
    if code != 0:
        return ["simulate: " + output]
    camera = ["--scale", "0.25", "--camera.origin", "8,124", "--fps", "1000"]
    frames = os.path.join(scratch, "r_%02d.png")
    code, output = run(grainflow, "render", "-q", sim, "--camera.width", "192",
                       "--camera.height", "128", *camera, "--time.start", "0.01", "-n", "3",
                       "-o", frames, "--truth", os.path.join(scratch, "rtruth.h5"))
    if code != 0:
        return ["render: " + output]
    dic = os.path.join(scratch, "rdic.h5")
    code, output = run(grainflow, "correlate", "-q", "--images", frames, "--facet", "24",
                       "--step", "12", *camera, "--camera.y_axis", "up",
                       "--camera.start_time", "0.01", "-o", dic)
    if code != 0:
        return ["correlate: " + output]
    for fmt in ("png", "svg", "pdf"):
        code, output = run(grainflow, "compare", "-q", "--dic", dic, "--sph", sim, "-o",
                           os.path.join(scratch, "cmp_%s.h5" % fmt), "--maps",
                           os.path.join(scratch, "maps_" + fmt), "--maps.format", fmt)
        if code != 0:
            return ["compare --maps.format %s: %s" % (fmt, output)]
    width, height = png_size(os.path.join(scratch, "maps_png", "stage_0001.png"))
    root = svg_root(os.path.join(scratch, "maps_svg", "stage_0001.svg"), failures, "maps")
    if (root.get("width"), root.get("height")) != ("%dpt" % width, "%dpt" % height):
        failures.append("maps: SVG %s x %s, the PNG is %d x %d"
                        % (root.get("width"), root.get("height"), width, height))
    if len(images(root)) != 9:
        failures.append("maps: %d embedded images, expected 9" % len(images(root)))
    gradients = [e for e in root.iter() if e.tag == SVG + "linearGradient"]
    if len(gradients) < 6:
        failures.append("maps: %d gradients, expected a colour bar in each of 6 figures"
                        % len(gradients))
    with open(os.path.join(scratch, "maps_pdf", "stage_0001.pdf"), "rb") as f:
        pdf = f.read()
    if not pdf.startswith(b"%PDF-"):
        failures.append("maps: the PDF does not start with %PDF-")
    box = re.search(rb"/MediaBox \[ *0 0 ([0-9.]+) ([0-9.]+) *\]", pdf)
    if not box or (float(box.group(1)), float(box.group(2))) != (width, height):
        failures.append("maps: PDF page box %s, the PNG is %d x %d"
                        % (box.group(0) if box else None, width, height))
    pictures = len(re.findall(rb"/Subtype */Image", pdf))
    if pictures != 9:
        failures.append("maps: %d images in the PDF, expected 9" % pictures)
    print("maps: %d x %d pt, %d images, %d gradients; PDF %d images"
          % (width, height, len(images(root)), len(gradients), pictures))
    return failures


if __name__ == "__main__":
    sys.exit(main())
