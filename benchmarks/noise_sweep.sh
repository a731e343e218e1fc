#!/usr/bin/env bash
# Catch rate against observation noise: the free-fall suite (seed 3, 60 trials per cell) with
# Gaussian position noise σ ∈ {0, 2, 5, 10, 20} mm and velocity noise 10σ per second, for the GCM
# controllers and the potential-field baselines; draws benchmarks/figures/noise.png.
#   benchmarks/noise_sweep.sh [OUT_DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${BIN:-$ROOT/build/bin/limbwave}"
OUT="${1:-$ROOT/bench-out/noise}"
cd "$ROOT"
args=()
for s in 0 0.002 0.005 0.01 0.02; do
  v=$(awk "BEGIN{print 10*$s}")
  "$BIN" bench --suite assets/suites/free-fall.yaml --controllers gcm-h3,gcm-h2,pf-khatib,pf-intercept,pf-dynamic \
    --trials 60 --seed 3 --set "observation.position_sigma=$s" --set "observation.velocity_sigma=$v" \
    --no-progress --out "$OUT/sigma$s" > /dev/null
  args+=("$s=$OUT/sigma$s/summary.json")
done
"$ROOT/build/benchmarks/noise_chart" "$ROOT/benchmarks/figures/noise.png" "free-fall, 60 trials per point, seed 3" "${args[@]}"
echo "chart: benchmarks/figures/noise.png"
