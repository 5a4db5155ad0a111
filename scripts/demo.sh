#!/usr/bin/env bash
# The main job on bundled data: installs the dependencies, builds, and runs the demo
# pipeline — a coarse fill-shoe die filling simulated with SPH, rendered as a high-speed
# speckle series, measured with the DIC engine, and compared with itself:
#   simulate -> render -> correlate -> compare (+ plot)
# Everything it writes goes to ./out/demo; the summary is printed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh
gf=./build/tools/grainflow
rm -rf out/demo
start=$(date +%s)
step() { echo; echo "== $* =="; }

step "1/5 simulate: SPH die filling (data/demo/die_filling.toml)"
$gf simulate --config data/demo/die_filling.toml
step "2/5 render: the run as a 2000 fps speckle series with known truth"
$gf render --config data/demo/render.toml
step "3/5 correlate: DIC of the rendered frames"
$gf correlate --config data/demo/correlate.toml
step "4/5 compare: DIC vs SPH on the DIC grid, maps and metrics"
$gf compare --config data/demo/compare.toml
step "5/5 plot: the measured speed over the frames"
$gf plot out/demo/dic.h5 --stage 5 -o out/demo/dic_speed_stage5.png

step "summary"
$gf info out/demo/compare.h5 | sed -n 1,8p  # sed reads it all: head would end info with SIGPIPE
echo
echo "mean over the stages (out/demo/compare.json; m/s, measured minus simulated):"
sed -n '/mean_over_stages/,/}$/p' out/demo/compare.json | sed -n '2,4p'
echo
echo "pictures: out/demo/maps/stage_*.png, out/demo/maps.mp4, out/demo/dic_speed_stage5.png"
echo "ParaView: open out/demo/simulation.xmf, out/demo/dic.xmf or out/demo/compare.xmf"
echo "demo pipeline: $(( $(date +%s) - start )) s"
