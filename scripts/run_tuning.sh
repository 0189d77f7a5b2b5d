#!/usr/bin/env bash
# The tuning results: three catalogue meshes, each tuned towards a different reference painting
# on a local 2-worker Dask cluster (resumable: re-running continues each study). REFS: the
# reference folder (default ../shared/references). TRIALS: trials per study (default 40).
set -euo pipefail
cd "$(dirname "$0")/.."
REFS="${REFS:-../shared/references}"
TRIALS="${TRIALS:-40}"
S=.venv/bin/sumie
for pair in "bunny:35_badashanren_attr_birds_handscroll" "bamboo:15_dongqichang_bamboo_plum" \
            "cow:17_xuwei_wangxizhi_goose"; do
    mesh="${pair%%:*}" painting="${pair#*:}"
    $S tune "$mesh" --reference "$REFS/$painting.jpg" --trials "$TRIALS" --engine dask --workers 2 --quiet \
        --out "results/tune_$mesh-$painting"
done
