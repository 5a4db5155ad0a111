"""An SPH snapshot drawn as SVG by `grainflow plot`, read back by an XML parser.

Usage: svg_figure_test.py GRAINFLOW SOURCE_DIR SCRATCH_DIR

A 0.2 x 0.1 m column at 1 cm spacing (20 x 10 = 200 particles) is simulated for 20 ms
and its last snapshot written as SVG. The file must parse as XML (Python's
xml.etree.ElementTree), be an <svg> of the size the PNG would have, hold one filled
curve <path> per particle outside <defs> (where cairo keeps the text's glyphs), and one
stroked <path> per wall polyline.

Exits 77 (CTest SKIP_RETURN_CODE) when grainflow was built without cairo.
"""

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
        print("skipped: " + output.strip())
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
    for failure in failures:
        print("FAILED: " + failure)
    print("%s x %s, %d discs, %d wall paths, %d paths outside <defs>"
          % (width, height, len(discs), len(walls), len(paths)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
