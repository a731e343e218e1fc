#!/usr/bin/env bash
# Quick start 1: set up, build, and run the main job on the built-in default scenario: one
# closed-loop Bullet trial of the GCM controller (gcm-h3) on fig4_hidden_ball.yaml, with its result
# record and a video.
#   scripts/quickstart.sh [SCENARIO [CONTROLLER]]
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$ROOT"
SCENARIO="${1:-assets/scenarios/fig4_hidden_ball.yaml}"
CONTROLLER="${2:-gcm-h3}"
OUT="${OUT:-$ROOT/run-out}"
mkdir -p "$OUT"
"$BUILD_DIR/bin/limbwave" run --scenario "$SCENARIO" --controller "$CONTROLLER" \
  --out "$OUT/result.json" --video "$OUT/trial.mp4"
