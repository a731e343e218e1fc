#!/usr/bin/env bash
# Runs one libFuzzer target with the project's limits, dictionary and seeds (tests/fuzz/README.md).
#   tests/fuzz/run.sh TARGET [libFuzzer options...]     e.g. tests/fuzz/run.sh csv -runs=1000000
# TARGET is scenario, suite, set, config or csv. BUILD (default build-fuzz) is the clang build with
# -DLIMBWAVE_FUZZ=ON. New inputs go to BUILD/corpus/TARGET; crashes, timeouts and OOMs to
# BUILD/artifacts/TARGET/. The seeds are read, never written.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BUILD="${BUILD:-$ROOT/build-fuzz}"
T="${1:?usage: tests/fuzz/run.sh scenario|suite|set|config|csv [libFuzzer options]}"
shift
case "$T" in
  scenario) SEEDS=("$ROOT/assets/scenarios" "$ROOT/assets/limbs") ;;
  suite) SEEDS=("$ROOT/assets/suites") ;;
  set | config | csv) SEEDS=("$ROOT/tests/fuzz/corpus/$T") ;;
  *) echo "unknown target '$T' (scenario, suite, set, config or csv)" >&2; exit 2 ;;
esac
BIN="$BUILD/tests/fuzz_$T"
[ -x "$BIN" ] || { echo "$BIN is not built: see tests/fuzz/README.md" >&2; exit 2; }
mkdir -p "$BUILD/corpus/$T" "$BUILD/artifacts/$T"
# Regression inputs seed the search too: the neighbourhood of an old bug is where new ones hide.
REG="$ROOT/tests/fuzz/regressions/$T"
[ -d "$REG" ] && SEEDS+=("$REG")
# No allocation stacks in reports and no fill of new memory: a quarter to a third more executions
# per second (the bodies allocate a lot). Re-run a crash input with ASAN_OPTIONS= for full stacks.
export ASAN_OPTIONS="${ASAN_OPTIONS-malloc_context_size=0:max_malloc_fill_size=0}"
exec "$BIN" "$BUILD/corpus/$T" "${SEEDS[@]}" -dict="$ROOT/tests/fuzz/limbwave.dict" \
  -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 -artifact_prefix="$BUILD/artifacts/$T/" "$@"
