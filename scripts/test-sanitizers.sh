#!/usr/bin/env bash
# The unit tests (not the catch-rate regressions) built with -fsanitize=address,undefined in
# build-asan/. A crash plugin raises SIGSEGV on purpose: ASan must let it through as a signal.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export BUILD_DIR="${BUILD_DIR:-$ROOT/build-asan}"
# No Python module or python plugin: an ASan-instrumented extension cannot load into an
# uninstrumented interpreter, and the interpreter's own allocations would read as leaks.
export CMAKE_ARGS="-DLIMBWAVE_WERROR=ON -DLIMBWAVE_SANITIZE=address,undefined -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLIMBWAVE_BUILD_BENCHMARKS=OFF -DLIMBWAVE_PYTHON=OFF"
export ASAN_OPTIONS="${ASAN_OPTIONS:-handle_segv=0:allow_user_segv_handler=1:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}"
exec "$ROOT/scripts/test.sh" -L unit -LE "regression|install" "$@"
