#!/usr/bin/env python3
"""Runs `grainflow correlate` on DIC Challenge 1.0 samples 5, 14 and 15 and compares the
results with the samples' known truth (README in the data folder). Prints Markdown
tables and writes an SVG plot of sample 14's measured vs true u(x).

    scripts/dic_challenge.py BUILD/tools/grainflow ../shared/data/dic-challenge OUT_DIR

With --shape-functions as a fourth argument it runs sample 14 only, once per IC-GN shape
function (first, second, auto), and prints the error of the column-averaged u per band of
x (the sinusoid's frequency grows along x) beside the first-order bias u''(w^2 - 1)/24
predicted from the truth, and draws the last image's errors (docs/images/
dic_challenge_14_shape.svg).

Python standard library only (the results are read from the per-pair CSV files)."""

import csv
import math
import os
import subprocess
import sys
import time


def correlate(grainflow, frames, out_dir, name, extra):
    """Links the reference and the deformed images as f_0.tif, f_1.tif, ... and correlates
    every deformed image against the reference (fixed scheme)."""
    work = os.path.join(out_dir, name)
    os.makedirs(work, exist_ok=True)
    for i, path in enumerate(frames):
        link = os.path.join(work, "f_%d.tif" % i)
        if os.path.lexists(link):
            os.remove(link)
        os.symlink(os.path.abspath(path), link)
    result = os.path.join(work, "run.h5")
    command = [grainflow, "correlate", "-q", "--images", os.path.join(work, "f_%d.tif"),
               "--pairs", "fixed", "--csv", "-o", result] + extra
    start = time.time()
    subprocess.run(command, check=True)
    seconds = time.time() - start
    pairs = []
    for k in range(len(frames) - 1):
        rows = []
        with open(os.path.join(work, "run_pair_%04d.csv" % k)) as f:
            reader = csv.reader(f)
            next(reader)
            for r in reader:
                rows.append((float(r[0]), float(r[1]), float(r[2]), float(r[3]),
                             float(r[6]), int(r[7])))
        pairs.append(rows)
    return pairs, seconds, " ".join(command[1:]).replace(out_dir, "OUT")


def truth_table(path):
    with open(path) as f:
        return [[float(v) for v in row] for row in csv.reader(f) if row]


def interpolate(table, column, x):
    i = min(max(int(math.floor(x)), 0), len(table) - 2)
    t = x - i
    return (1 - t) * table[i][column] + t * table[i + 1][column]


def stats(values):
    n = len(values)
    mean = sum(values) / n
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / n)
    rms = math.sqrt(sum(v * v for v in values) / n)
    return mean, std, rms


def valid(rows):
    return [r for r in rows if r[5] == 0]


def sample05(grainflow, data, out):
    d = os.path.join(data, "sample05")
    frames = [os.path.join(d, n) for n in ("reference.tif", "x0.00_y0.00.tif", "x0.10_y0.10.tif")]
    pairs, seconds, command = correlate(grainflow, frames, out, "sample05",
                                        ["--facet", "32", "--step", "8"])
    truth = truth_table(os.path.join(d, "command.csv"))
    print("### Sample 5: subpixel translation, 512 x 512, noise\n")
    print("`grainflow %s` (%.1f s)\n" % (command, seconds))
    print("| image | true u = v [px] | facets valid | u bias [px] | u std [px] | v bias [px] | v std [px] |")
    print("|---|---|---|---|---|---|---|")
    for k, name in enumerate(("x0.00_y0.00", "x0.10_y0.10")):
        rows = valid(pairs[k])
        eu = [r[2] - interpolate(truth, 1 + k, r[0]) for r in rows]
        ev = [r[3] - interpolate(truth, 1 + k, r[0]) for r in rows]
        mu, su, _ = stats(eu)
        mv, sv, _ = stats(ev)
        print("| %s | %.2f | %d / %d | %+.4f | %.4f | %+.4f | %.4f |" %
              (name, truth[0][1 + k], len(rows), len(pairs[k]), mu, su, mv, sv))
    print()


def sample14(grainflow, data, out, svg_path):
    d = os.path.join(data, "sample14")
    names = ("L1_amp0.1", "L3_amp0.1", "L5_amp0.1")
    frames = [os.path.join(d, "reference.tif")] + [os.path.join(d, n + ".tif") for n in names]
    pairs, seconds, command = correlate(grainflow, frames, out, "sample14",
                                        ["--facet", "25", "--step", "4"])
    truth = truth_table(os.path.join(d, "command.csv"))
    print("### Sample 14: sinusoidal u(x) of growing frequency, amplitude 0.1 px, 2048 x 589\n")
    print("`grainflow %s` (%.1f s)\n" % (command, seconds))
    print("Column-averaged u of the valid facets at each grid column against the true u(x).\n")
    print("| image | facets valid | RMSE u [px] | max abs error [px] | error / amplitude, x < 1000 | error / amplitude, x >= 1000 |")
    print("|---|---|---|---|---|---|")
    curves = []
    for k, name in enumerate(names):
        rows = valid(pairs[k])
        columns = {}
        for r in rows:
            columns.setdefault(r[0], []).append(r[2])
        xs = sorted(columns)
        measured = [sum(columns[x]) / len(columns[x]) for x in xs]
        true = [interpolate(truth, 1 + 2 * k, x) for x in xs]
        err = [m - t for m, t in zip(measured, true)]
        _, _, rms = stats(err)
        left = [abs(e) for x, e in zip(xs, err) if x < 1000]
        right = [abs(e) for x, e in zip(xs, err) if x >= 1000]
        print("| %s | %d / %d | %.4f | %.4f | %.1f %% | %.1f %% |" %
              (name, len(rows), len(pairs[k]), rms, max(abs(e) for e in err),
               100 * max(left) / 0.1, 100 * max(right) / 0.1))
        curves.append((name, xs, measured, true))
    print()
    write_svg(svg_path, curves[0])


def write_error_svg(path, name, xs, predicted, first, second):
    """Sample 14's column-mean error of u against x: first order, second order and the
    first-order bias predicted from the truth."""
    width, height, pad = 900, 300, 40
    x_max, scale = 2048.0, 0.03
    def px(x):
        return pad + (width - 2 * pad) * x / x_max
    def py(u):
        return height / 2 - (height / 2 - pad) * u / scale
    def polyline(values, colour, dash=""):
        points = " ".join("%.1f,%.1f" % (px(x), py(u)) for x, u in zip(xs, values))
        return ('<polyline fill="none" stroke="%s" stroke-width="1.1" %s points="%s"/>' %
                (colour, dash, points))
    lines = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d">' % (width, height),
             '<rect width="100%" height="100%" fill="white"/>',
             '<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#999"/>' %
             (pad, py(0), width - pad, py(0)),
             polyline(first, "#d62728"), polyline(second, "#1f77b4"),
             polyline(predicted, "#222", 'stroke-dasharray="4 2"'),
             '<text x="%d" y="20" font-family="sans-serif" font-size="13">DIC Challenge sample 14 '
             '(%s): error of the column-mean u [px], first order (red), second order (blue), '
             'predicted first-order bias (dashed)</text>' % (pad, name)]
    for u in (-0.02, 0.02):
        lines.append('<text x="2" y="%.1f" font-family="sans-serif" font-size="11">%+.2f</text>' %
                     (py(u) + 4, u))
    for x in range(0, 2049, 512):
        lines.append('<text x="%.1f" y="%d" font-family="sans-serif" font-size="11">%d</text>' %
                     (px(x) - 10, height - 10, x))
    lines.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def sample14_shapes(grainflow, data, out, svg_path):
    d = os.path.join(data, "sample14")
    names = ("L1_amp0.1", "L3_amp0.1", "L5_amp0.1")
    frames = [os.path.join(d, "reference.tif")] + [os.path.join(d, n + ".tif") for n in names]
    truth = truth_table(os.path.join(d, "command.csv"))
    facet = 25
    shapes = ("first", "second", "auto")
    runs = {}
    for shape in shapes:
        runs[shape] = correlate(grainflow, frames, out, "sample14_" + shape,
                                ["--facet", str(facet), "--step", "4",
                                 "--shape-function", shape])
    print("### Sample 14 by shape function\n")
    for shape in shapes:
        print("`grainflow %s` (%.1f s)\n" % (runs[shape][2], runs[shape][1]))
    bands = ((0, 512), (512, 1024), (1024, 1536), (1536, 2036))
    print("Column-averaged u of the valid facets against the true u(x), per band of x. "
          "Predicted: the first-order bias u''(w^2 - 1)/24 (w = %d px, u'' from the truth's "
          "strain column), its rms over the band's columns. Bias share: the column-mean "
          "error regressed on the predicted bias (1: all of it, 0: none), where the "
          "predicted rms is at least 0.001 px.\n" % facet)
    print("| image | x [px] | shortest period [px] | predicted bias rms [px] | " +
          " | ".join("%s: bias share | %s: RMSE [px]" % (s, s) for s in shapes) + " |")
    print("|---|---|---|---|" + "---|---|" * len(shapes))
    for k, name in enumerate(names):
        strain = [row[2 + 2 * k] * 1e-6 for row in truth]
        curvature = [0.0] + [(strain[i + 1] - strain[i - 1]) / 2
                             for i in range(1, len(strain) - 1)] + [0.0]
        errors = {}
        for shape in shapes:
            columns = {}
            for r in valid(runs[shape][0][k]):
                columns.setdefault(r[0], []).append(r[2])
            errors[shape] = {x: sum(v) / len(v) - interpolate(truth, 1 + 2 * k, x)
                             for x, v in columns.items()}
        for a, b in bands:
            xs = [x for x in errors["first"] if a <= x < b]
            predicted = {x: curvature[int(round(x))] * (facet * facet - 1) / 24 for x in xs}
            _, _, predicted_rms = stats(list(predicted.values()))
            # The shortest local period in the band, from the largest |u''| = A (2 pi / period)^2.
            largest = max(abs(curvature[int(round(x))]) for x in xs)
            period = 2 * math.pi / math.sqrt(largest / 0.1) if largest > 0 else float("inf")
            cells = []
            for shape in shapes:
                e = errors[shape]
                rms = stats([e[x] for x in xs if x in e])[2]
                if predicted_rms < 0.001:  # far below the noise: the share says nothing
                    cells.append("- | %.4f" % rms)
                    continue
                share = (sum(e[x] * predicted[x] for x in xs if x in e) /
                         sum(predicted[x] ** 2 for x in xs if x in e))
                cells.append("%.2f | %.4f" % (share, rms))
            print("| %s | %d-%d | %.0f | %.4f | %s |" % (name, a, b, period, predicted_rms,
                                                      " | ".join(cells)))
        if k == len(names) - 1:
            xs = sorted(x for x in errors["first"] if x in errors["second"])
            write_error_svg(svg_path, name, xs,
                            [curvature[int(round(x))] * (facet * facet - 1) / 24 for x in xs],
                            [errors["first"][x] for x in xs], [errors["second"][x] for x in xs])
    print()


def write_svg(path, curve):
    name, xs, measured, true = curve
    width, height, pad = 900, 300, 40
    x_max = 2048.0
    def px(x):
        return pad + (width - 2 * pad) * x / x_max
    def py(u):
        return height / 2 - (height / 2 - pad) * u / 0.15
    def polyline(values, colour, dash=""):
        points = " ".join("%.1f,%.1f" % (px(x), py(u)) for x, u in zip(xs, values))
        return ('<polyline fill="none" stroke="%s" stroke-width="1.2" %s points="%s"/>' %
                (colour, dash, points))
    lines = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d">' % (width, height),
             '<rect width="100%" height="100%" fill="white"/>',
             '<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#999"/>' %
             (pad, py(0), width - pad, py(0)),
             polyline(true, "#222", 'stroke-dasharray="4 2"'),
             polyline(measured, "#d62728"),
             '<text x="%d" y="20" font-family="sans-serif" font-size="13">DIC Challenge sample 14 '
             '(%s): u(x) [px], true (dashed) and measured (red), x = 0 ... 2048 px</text>' % (pad, name)]
    for u in (-0.1, 0.1):
        lines.append('<text x="4" y="%.1f" font-family="sans-serif" font-size="11">%+.1f</text>' %
                     (py(u) + 4, u))
    for x in range(0, 2049, 512):
        lines.append('<text x="%.1f" y="%d" font-family="sans-serif" font-size="11">%d</text>' %
                     (px(x) - 10, height - 10, x))
    lines.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def sample15(grainflow, data, out):
    d = os.path.join(data, "sample15")
    levels = (50, 100, 150, 200, 250, 300, 350, 400)
    frames = [os.path.join(d, "reference.tif")] + \
        [os.path.join(d, "P200_K%d_N2.tif" % k) for k in levels]
    pairs, seconds, command = correlate(grainflow, frames, out, "sample15",
                                        ["--facet", "31", "--step", "10"])
    truth = truth_table(os.path.join(d, "command.csv"))
    print("### Sample 15: displacement v(y) in eight levels, 2000 x 1000\n")
    print("`grainflow %s` (%.1f s)\n" % (command, seconds))
    print("Row-averaged v of the valid facets at each grid row against the true v(y); u is 0.\n")
    print("Plateaus: rows where the true v varies by less than 0.01 px over the facet height")
    print("(elsewhere the steps of v(y) are narrower than a facet, a spatial-resolution limit).\n")
    print("| image | facets valid | RMSE row-mean v [px] | max abs error [px] | RMSE row-mean v on plateaus [px] | RMSE u [px] |")
    print("|---|---|---|---|---|---|")
    for k, level in enumerate(levels):
        rows = valid(pairs[k])
        by_row = {}
        for r in rows:
            by_row.setdefault(r[1], []).append(r[3])
        ys = sorted(y for y in by_row if y <= len(truth) - 2)
        err = [sum(by_row[y]) / len(by_row[y]) - interpolate(truth, 1 + k, y) for y in ys]
        def flat(y):
            values = [truth[j][1 + k] for j in range(max(0, int(y) - 15),
                                                    min(len(truth), int(y) + 17))]
            return max(values) - min(values) < 0.01
        plateau = [e for y, e in zip(ys, err) if flat(y)]
        _, _, rms = stats(err)
        _, _, rms_single = stats(plateau)
        _, _, rms_u = stats([r[2] for r in rows])
        print("| P200_K%d_N2 | %d / %d | %.4f | %.4f | %.4f | %.4f |" %
              (level, len(rows), len(pairs[k]), rms, max(abs(e) for e in err), rms_single, rms_u))
    print()


def main():
    if len(sys.argv) == 5 and sys.argv[4] == "--shape-functions":
        os.makedirs(sys.argv[3], exist_ok=True)
        svg = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "images",
                           "dic_challenge_14_shape.svg")
        sample14_shapes(*sys.argv[1:4], svg)
        return
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    grainflow, data, out = sys.argv[1:]
    os.makedirs(out, exist_ok=True)
    svg = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "images",
                       "dic_challenge_14.svg")
    sample05(grainflow, data, out)
    sample14(grainflow, data, out, svg)
    sample15(grainflow, data, out)


if __name__ == "__main__":
    main()
