#!/usr/bin/env bash
# Issue 13's ink_look runs: both presets on every catalogue mesh and three scenes at 1024x768 and
# 3840x2160, the turntables, then the targets table and the sheet beside the paintings
# (about 8 minutes on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
REFS="${REFS:-../shared/references}"
S=.venv/bin/sumie
$S run experiments/ink_look.toml --quiet
# At 4K the edge tolerance scales with the frame (2 px at 768 rows = 5.625 px at 2160: the same
# angle, as BSDS states its tolerance as a fraction of the image diagonal).
$S run experiments/ink_look.toml --quiet --out results/ink_look_4k --set render.width=3840 --set render.height=2160 \
    --set render.frames=2 --set evaluation.tolerance_px=5.625
$S run experiments/ink_look_turntable.toml --quiet
.venv/bin/python scripts/ink_look_report.py "$REFS"
