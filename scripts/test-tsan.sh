#!/usr/bin/env bash
# ThreadSanitizer on the OpenMP paths (docs/reliability.md, "ThreadSanitizer"): clang with
# LLVM's OpenMP runtime (libomp) and its TSan tool Archer, which tells TSan about OpenMP's
# barriers, reductions and task dependences (GCC's libgomp is not instrumented and its
# barriers look like races). Builds ./build-tsan (RelWithDebInfo) and runs the tests that
# exercise parallel loops, with 4 threads on any number of cores. Any report fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
archer() { echo "$(dirname "$(readlink -f "$(command -v clang++)")")/../lib/libarcher.so"; }
if ! command -v clang++ >/dev/null || [ ! -f "$(archer)" ]; then
  apt-get install -y -qq --no-install-recommends clang libomp-14-dev >/dev/null
fi

# test binary (relative to build-tsan/tests) and the Catch2 test spec to run
runs=(
  "dic/dic_fft_correlator_test|"
  "dic/dic_accuracy_test|subpixel translations: IC-GN removes peak locking"
  "dic/synth_test|frames are identical for any thread count*"
  "sph/sph_determinism_test|"
  "sph/sph_run_test|"
  "compare/resample_test|"
  "compare/render_test|"
)
targets=(grainflow)
for run in "${runs[@]}"; do
  binary=${run%%|*}
  targets+=("${binary##*/}")
done

cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_C_FLAGS="-fsanitize=thread -fno-omit-frame-pointer" \
  -DCMAKE_CXX_FLAGS="-fsanitize=thread -fno-omit-frame-pointer" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" -DGRAINFLOW_OPENMP=ON \
  -DGRAINFLOW_BENCHMARKS=OFF >/dev/null
cmake --build build-tsan --parallel 2 --target "${targets[@]}"

export OMP_TOOL_LIBRARIES="$(archer)"
export ARCHER_OPTIONS="verbose=1"
export OMP_NUM_THREADS=4
export TSAN_OPTIONS="halt_on_error=1 exitcode=66 second_deadlock_stack=1 print_suppressions=1 suppressions=$PWD/tests/tsan.supp"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

failed=0
check() {  # name, command...
  local name=$1
  shift
  local log="$scratch/$name.log"
  local start=$SECONDS
  if "$@" >"$log" 2>&1 && ! grep -q "WARNING: ThreadSanitizer" "$log"; then
    echo "clean   $name ($((SECONDS - start)) s)$(awk '/^ *[0-9]+ (race|race_top|deadlock):/ {
      printf "%s %s %s", (n++ ? "," : "; suppressed:"), $1, $2 }' "$log")"
  else
    echo "FAILED  $name ($((SECONDS - start)) s):"
    grep -A30 "WARNING: ThreadSanitizer" "$log" | head -60 || tail -30 "$log"
    failed=1
  fi
  grep -q "Archer detected OpenMP application with TSan" "$log" ||
    { echo "        (Archer was not loaded: OpenMP synchronisation unknown to TSan)"; failed=1; }
}

for run in "${runs[@]}"; do
  binary=${run%%|*}
  spec=${run#*|}
  (cd "$scratch" && mkdir -p "${binary##*/}")
  if [ -n "$spec" ]; then
    check "${binary##*/}" env -C "$scratch/${binary##*/}" "$PWD/build-tsan/tests/$binary" "$spec"
  else
    check "${binary##*/}" env -C "$scratch/${binary##*/}" "$PWD/build-tsan/tests/$binary"
  fi
done

# The program end to end: a series rendered, correlated with 4 threads (facets in
# parallel, IC-GN) and a short simulation.
g=build-tsan/tools/grainflow
check synth "$g" synth --motion translation --ux 0.4 --uy 0.2 --image.width 128 \
  --image.height 128 --image.frames 3 -o "$scratch/f_%03d.png" --truth "$scratch/t.h5" -q
check correlate "$g" correlate --images "$scratch/f_%03d.png" --facet 32 --step 16 --fps 1000 \
  --scale 0.1 --run.threads 4 -o "$scratch/run.h5" -q
check simulate "$g" simulate --config data/scenarios/column_collapse.toml \
  --particles.spacing 0.01 --time.end 0.01 -o "$scratch/sim.h5" -q

exit $failed
