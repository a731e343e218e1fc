#!/usr/bin/env bash
# Tunes the potential-field baselines on the tuning suite ONLY (assets/suites/tuning.yaml, seed 7):
# a 4 × 4 (pf-khatib, pf-intercept) or 4 × 3 (pf-dynamic) grid of the two main gains, 60 trials per cell. Prints each cell's catch rate
# (summary.md) so the best cell can become the default in plugin/controllers/pf/pf_field.hpp.
# Evaluation suites use a different seed and never see these runs.
#   benchmarks/tune_baselines.sh [OUT_DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${BIN:-$ROOT/build/bin/limbwave}"
OUT="${1:-$ROOT/bench-out/tuning}"
ctrls=() configs=()
for kp in 50 100 200 400; do
  for eta in 0.0001 0.0003 0.001 0.003; do
    for c in pf-khatib pf-intercept; do
      tag="$c@kp${kp}_eta${eta}"
      ctrls+=("$tag"); configs+=(--config "$tag={\"k_p\": $kp, \"eta\": $eta}")
    done
  done
done
for kv in 1 2 4 8; do
  for eta in 0.005 0.01 0.02; do
    tag="pf-dynamic@kv${kv}_eta${eta}"
    ctrls+=("$tag"); configs+=(--config "$tag={\"k_v\": $kv, \"eta\": $eta}")
  done
done
IFS=,; list="${ctrls[*]}"; unset IFS
cd "$ROOT"
"$BIN" bench --suite assets/suites/tuning.yaml --controllers "$list" "${configs[@]}" --trials 60 --seed 7 --out "$OUT"
cat "$OUT/summary.md"
