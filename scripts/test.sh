#!/usr/bin/env bash
# The test command: installs the dependencies, builds, and runs the whole CTest suite.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh --with-viewers
./scripts/build.sh
cd build
ctest --output-on-failure --parallel "$(nproc)" --timeout 900
