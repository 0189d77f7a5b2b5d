#!/usr/bin/env bash
# Issue 13's ink_look runs: both presets on every catalogue mesh and three scenes at 1024x768 and
# 3840x2160, the turntables, then the targets table and the sheet beside the paintings.
set -euo pipefail
cd "$(dirname "$0")/.."
REFS="${REFS:-../shared/references}"
S=.venv/bin/sumie
$S run experiments/ink_look.toml --quiet
$S run experiments/ink_look.toml --quiet --out results/ink_look_4k --set render.width=3840 --set render.height=2160 \
    --set render.frames=2
$S run experiments/ink_look_turntable.toml --quiet
.venv/bin/python scripts/ink_look_report.py "$REFS"
