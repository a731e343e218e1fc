#!/usr/bin/env bash
# Quick start 1: set up, build, and run the main job on the built-in default scenario.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$ROOT"
SCENARIO="${1:-assets/scenarios/fig2_falling_ball.yaml}"
"$BUILD_DIR/bin/limbwave" validate "$SCENARIO"
