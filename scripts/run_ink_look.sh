#!/usr/bin/env bash
# Issue 13's ink_look runs: both presets on every catalogue mesh and three scenes at 1024x768 and
# 3840x2160, the turntables, then the targets table and the sheet beside the paintings
# (about 12 minutes on 2 cores, and 4 for the seeds): the numbers of results/README.md section 14.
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
# How much of the likeness is the aged paper: the same run without it (no thumbnails needed).
$S run experiments/ink_look.toml --quiet --out results/ink_look_no_paper_age --set style.paper_age=0.0 \
    --set report.thumbnail=0 --set report.sheets=false
# How much of it is one draw: the 1024x768 run again for seeds 1-4 (the paper, the brushes and the
# strokes' jitter are seeded; no thumbnails or sheets needed).
for seed in 1 2 3 4; do
    $S run experiments/ink_look.toml --quiet --out "results/ink_look_seeds/seed$seed" --set seed="$seed" \
        --set report.thumbnail=0 --set report.sheets=false
done
.venv/bin/python scripts/ink_look_report.py "$REFS"
for preset in faithful ink; do  # per pass, each preset at its own default view
    $S bench bunny bamboo sphere-482 --passes --frames 20 --warmup 3 --preset "$preset" \
        --record "results/ink_look/bench_$preset.json"
done
