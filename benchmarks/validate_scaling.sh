#!/usr/bin/env bash
# Wall time of `limbwave validate` on scenarios with N faulty objects (benchmarks/faulty_scenario.py),
# to show how validation scales with the number of problems (issue #19: it was super-linear).
#   benchmarks/validate_scaling.sh [N...]          (default 2000 6000 20000)
# MODES (default "mixed overlap undecodable"), BIN (default build/bin/limbwave), REPS (best of, default 3).
# Prints one line per mode and N: seconds (best of REPS), diagnostics, microseconds per object.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${BIN:-$ROOT/build/bin/limbwave}"
REPS="${REPS:-3}"
SIZES=("$@")
[ ${#SIZES[@]} -eq 0 ] && SIZES=(2000 6000 20000)
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
mkdir -p "$WORK/scenarios"
ln -s "$ROOT/assets/limbs" "$WORK/limbs"
printf '%-12s %7s %9s %12s %10s\n' mode N seconds diagnostics us/object
for mode in ${MODES:-mixed overlap undecodable}; do
  for n in "${SIZES[@]}"; do
    f="$WORK/scenarios/faulty-$mode-$n.yaml"
    python3 "$ROOT/benchmarks/faulty_scenario.py" "$n" "$mode" > "$f"
    best=""
    for _ in $(seq "$REPS"); do
      # The diagnostics are counted as they stream (N²/2 of them made hundreds of MB before the fix).
      t0=$(date +%s.%N)
      diags=$({ "$BIN" validate -q "$f" 2>&1 >/dev/null || true; } | grep -c "^$f:" || true)
      t1=$(date +%s.%N)
      best=$(echo "$t0 $t1 ${best:-1e9}" | awk '{d = $2 - $1; print (d < $3 ? d : $3)}')
    done
    printf '%-12s %7d %9.2f %12d %10.0f\n' "$mode" "$n" "$best" "$diags" "$(echo "$best $n" | awk '{print 1e6 * $1 / $2}')"
  done
done
