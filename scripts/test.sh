#!/usr/bin/env bash
# Quick start 2: set up, build, and run the whole test suite (ctest). Extra arguments go to ctest,
# e.g. `scripts/test.sh -L unit` or `scripts/test.sh -R Lattice`.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$BUILD_DIR"
ctest --output-on-failure -j"$JOBS" "$@"
