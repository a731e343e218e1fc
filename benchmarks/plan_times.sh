#!/usr/bin/env bash
# Closed-loop planning times of a controller (default gcm-h3): 12 trials (fig2, fig4, moving_bar and
# two_balls, or $SCENARIOS; seeds 1–3, 2 mm position / 20 mm/s velocity observation noise so that every trial
# re-plans), then p50 / p95 / max over every plan of every trial.
#   benchmarks/plan_times.sh [CONTROLLER] [OUT_DIR]
# SCENARIOS="dodge" benchmarks/plan_times.sh: other scenarios of assets/scenarios (default the four).
# CONFIG='{"plan_latency": 0.1}' benchmarks/plan_times.sh: the same with a modelled planning time
# (the world does not wait for the planner; a plan is in time when its plan_ms ≤ the latency).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${BIN:-$ROOT/build/bin/limbwave}"
CTRL="${1:-gcm-h3}"
OUT="${2:-$ROOT/bench-out/plan-times-$CTRL}"
mkdir -p "$OUT"
cd "$ROOT"
SCENARIOS="${SCENARIOS:-fig2_falling_ball fig4_hidden_ball moving_bar two_balls}"
NTRIALS=0
for sc in $SCENARIOS; do
  for seed in 1 2 3; do
    "$BIN" run --scenario "assets/scenarios/$sc.yaml" --controller "$CTRL" --seed "$seed" \
      --set observation.position_sigma=0.002 --set observation.velocity_sigma=0.02 \
      --config "${CONFIG:-{\}}" --out "$OUT/$sc-$seed.json" | head -1
    NTRIALS=$((NTRIALS + 1))
  done
done
# Every element of every "plan_ms" array (result_json writes one number per line).
awk '/"plan_ms": \[/ {on = 1; next} on && /\]/ {on = 0} on {gsub(/[ ,]/, ""); if ($0 != "") print}' \
  $(for sc in $SCENARIOS; do echo "$OUT/$sc"-[123].json; done) |
  sort -g | awk -v ctrl="$CTRL" -v n="$NTRIALS" '{v[NR] = $1} END {
    if (NR == 0) { print "no plans recorded"; exit 1 }
    i50 = int(0.50 * (NR - 1)) + 1; i95 = int(0.95 * (NR - 1)) + 1
    printf "%s: %d plans in %d trials: p50 %.1f ms, p95 %.1f ms, max %.1f ms\n", ctrl, NR, n, v[i50], v[i95], v[NR] }'
