#!/usr/bin/env bash
# The 2-D column-collapse validation of docs/validation.md ("Column collapse: runout and
# final height vs aspect ratio"), outside CI: L0 = 50 mm, aspect ratios 0.5, 1, 2 and 4
# at 20, 30 and 40 particles across L0, to t = 15 sqrt(H0/g), against Lube et al. (2005),
# (L - L0)/L0 = 1.2 a for a < 2.3, 1.9 a^(2/3) above. About 15 min on one core with the
# default keys; extra arguments go to every run (e.g. --material.mu_i_delta 0.26
# --material.grain_diameter 0.0004 --material.grain_density 2650).
#
#   bash scripts/validate-collapse.sh [--solver.cfl 0.3 ...]      -> out/validate-collapse/
#
# GEOMETRY=axisymmetric runs the axisymmetric collapse of a cylinder of radius L0 instead
# (Lube et al. 2004: (r - r0)/r0 = 1.24 a for a < 1.7, 1.6 a^(1/2) above; h/r0 = a for
# a < 1, 0.88 a^(1/6) for 1.7 < a < 10); ASPECTS="0.5 1 ..." picks the aspect ratios,
# CONFIG=data/scenarios/column_collapse_axisymmetric.toml paper C's granular MOP.
#
# GEOMETRY=3d with CONFIG=data/scenarios/column_collapse_3d.toml runs the same cylinder in
# 3-D against the same laws (add --column.symmetry quarter for a quarter of the work).
#
# Prints one Markdown row per aspect ratio: the front (connected deposit) per spacing,
# its excess over Lube's law, the change between the two finest spacings; the same for
# the mass front (the edge within which 99 % of the mass lies, which does not follow the
# deposit's one-particle tongue); H/L0 (and its law where one holds).
set -euo pipefail
cd "$(dirname "$0")/.."
gf=./build/tools/grainflow
[ -x "$gf" ] || ./scripts/build.sh
out=out/validate-collapse
mkdir -p "$out"
spacings=${SPACINGS:-"0.0025 0.001666667 0.00125"}  # SPACINGS="..." for a quicker look
geometry=${GEOMETRY:-plane_strain}
config=${CONFIG:-data/scenarios/column_collapse.toml}  # CONFIG=... for another material
aspects=${ASPECTS:-"0.5 1 2 4"}
across=$(awk -v s="$spacings" 'BEGIN { n = split(s, d, " "); for (i = 1; i <= n; i++)
  printf("%s%.0f", (i > 1 ? " / " : ""), 0.05 / d[i]) }')
echo "| a | Lube | front at $across across (excess) | two finest | mass front (excess) | two finest | H/L0 at $across | Lube H/L0 |"
echo "|---|---|---|---|---|---|---|---|"
for a in $aspects; do
  h=$(awk -v a="$a" 'BEGIN { print 0.05 * a }')
  t=$(awk -v h="$h" 'BEGIN { print 15 * sqrt(h / 9.81) }')
  floor=$(awk -v a="$a" 'BEGIN { f = 0.05 * (1 + 2.5 * a) + 0.1; print (f > 0.6 ? f : 0.6) }')
  fronts="" masses="" heights=""
  for dx in $spacings; do
    name="$out/${geometry}_a${a}_dx${dx}"
    OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} "$gf" simulate -q \
      --config "$config" --scenario.geometry "$geometry" --column.width 0.05 --column.height "$h" \
      --column.floor_length "$floor" --particles.spacing "$dx" --time.end "$t" \
      --output.snapshot_interval 0 -o "$name.h5" "$@" >"$name.log" 2>&1
    # The last row of the time series: the fronts and the height by their header names.
    row=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
                   { f = $col["front [m]"]; m = $col["mass_front [m]"]; h = $col["height [m]"] }
                   END { print f, m, h }' "$name.csv")
    read -r front mass height <<<"$row"
    fronts="$fronts $front"
    masses="$masses $mass"
    heights="$heights $height"
  done
  awk -v a="$a" -v fronts="$fronts" -v masses="$masses" -v heights="$heights" \
      -v geometry="$geometry" 'BEGIN {
    if (geometry != "plane_strain") {
      lube = a < 1.7 ? 1.24 * a : 1.6 * a ^ 0.5
      lube_h = a < 1 ? sprintf("%.2f", a) : a > 1.7 && a < 10 ? sprintf("%.2f", 0.88 * a ^ (1 / 6)) : "-"
    } else {
      lube = a < 2.3 ? 1.2 * a : 1.9 * a ^ (2 / 3)
      lube_h = "-"
    }
    n = split(fronts, f, " "); split(masses, mf, " "); split(heights, hh, " ")
    line = ""; mline = ""; hl = ""
    for (i = 1; i <= n; i++) {
      r = (f[i] - 0.05) / 0.05
      run[i] = r
      line = line sprintf("%s%.2f (%+.0f %%)", i > 1 ? " / " : "", r, 100 * (r / lube - 1))
      rm = (mf[i] - 0.05) / 0.05
      mrun[i] = rm
      mline = mline sprintf("%s%.2f (%+.0f %%)", i > 1 ? " / " : "", rm, 100 * (rm / lube - 1))
      hl = hl sprintf("%s%.2f", i > 1 ? " / " : "", hh[i] / 0.05)
    }
    two = n > 1 ? sprintf("%+.0f %%", 100 * (run[n] / run[n - 1] - 1)) : "-"
    mtwo = n > 1 ? sprintf("%+.0f %%", 100 * (mrun[n] / mrun[n - 1] - 1)) : "-"
    printf "| %s | %.2f | %s | %s | %s | %s | %s | %s |\n", a, lube, line, two, mline, mtwo, hl, lube_h
  }'
done
