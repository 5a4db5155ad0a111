#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz (clang, ASan + UBSan, ./build-fuzz) and runs
# each for a while:   scripts/fuzz.sh [SECONDS] [TARGET ...]
# SECONDS per target (default 600); targets: config image h5 external (default: all, one after the
# other). The checked-in corpus tests/fuzz/corpus/<target> seeds each run and is not
# written; what the run adds goes to build-fuzz/corpus/<target>, a crashing input to
# build-fuzz/findings/<target>/, the log to build-fuzz/fuzz-<target>.log. A finding fails
# the script; fix it, copy the input into tests/fuzz/corpus/<target>/ as a regression
# (replay_fuzz_<target> then checks it in the ordinary suite) and run again.
# FUZZ_KEEP_GOING=1 runs libFuzzer in fork mode, going on after a crash, a timeout or an
# out-of-memory, so that one run collects every finding.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
command -v clang++ >/dev/null || apt-get install -y -qq --no-install-recommends clang >/dev/null
seconds=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(config image h5 external)

CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DGRAINFLOW_FUZZ=ON -DGRAINFLOW_OPENMP=OFF -DGRAINFLOW_BENCHMARKS=OFF >/dev/null
cmake --build build-fuzz --parallel 2 --target "${targets[@]/#/fuzz_}"

# Full malloc stacks: HDF5 has no frame pointers, and the leak suppressions name frames
# below it (tests/fuzz/lsan.supp).
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0"
status=0
for target in "${targets[@]}"; do
  mkdir -p "build-fuzz/corpus/$target" "build-fuzz/findings/$target"
  extra=()
  [ "${FUZZ_KEEP_GOING:-0}" = 1 ] && extra+=(-fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
  [ -f "tests/fuzz/$target.dict" ] && extra+=("-dict=tests/fuzz/$target.dict")
  echo "fuzz_$target: ${seconds} s" >&2
  if ! "build-fuzz/tests/fuzz/fuzz_$target" "build-fuzz/corpus/$target" "tests/fuzz/corpus/$target" \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="build-fuzz/findings/$target/" "${extra[@]}" \
      >"build-fuzz/fuzz-$target.log" 2>&1; then
    echo "fuzz_$target: FINDING, see build-fuzz/fuzz-$target.log and build-fuzz/findings/$target/" >&2
    status=1
  fi
  grep -E '^#[0-9]+ +DONE|^stat::' "build-fuzz/fuzz-$target.log" >&2 || tail -3 "build-fuzz/fuzz-$target.log" >&2
  if [ -n "$(ls -A "build-fuzz/findings/$target")" ]; then
    echo "fuzz_$target: findings in build-fuzz/findings/$target:" >&2
    ls "build-fuzz/findings/$target" >&2
    status=1
  fi
done
exit $status
