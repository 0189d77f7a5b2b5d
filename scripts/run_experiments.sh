#!/usr/bin/env bash
# Rebuilds every committed result: each shipped experiment into results/<name>/ (resumable:
# re-running skips finished cells whose key is unchanged), the reference and likeness validation,
# the compare sheets, bench-ops and the ink look (scripts/run_ink_look.sh). Timed experiments run with one worker so frame times are not
# shared with another process. References: REFS (default ../shared/references).
set -euo pipefail
cd "$(dirname "$0")/.."
REFS="${REFS:-../shared/references}"
S=.venv/bin/sumie
for name in demo thesis_table_4_1 catalogue remeshing_before_after speed_vs_accuracy renderer_upgrades; do
    $S run "experiments/$name.toml" --quiet
done
for name in thesis_figures stability; do
    $S run "experiments/$name.toml" --quiet --workers 2
done
$S validate-likeness --references "$REFS" --out results/painting_likeness
{
    echo "# Reference paintings scored by the toolkit's own transform"
    echo
    echo "Command: \`sumie evaluate $REFS/*.jpg --references $REFS --border 0.03\`"
    echo "(each painting against the other 19: leave-one-out). Sources and licences: $REFS/MANIFEST.tsv."
    echo
    $S evaluate "$REFS"/*.jpg --references "$REFS" --border 0.03
} > results/references.md
$S compare sphere-482 --recipe lowpoly-fix --truth sphere-58082 -o results/compare/sphere-482 > /dev/null
$S compare cartoon-airplane --recipe lowpoly-fix -o results/compare/cartoon-airplane > /dev/null
$S bench-ops > results/compare/bench_ops.md
# The ink look against the faithful pipeline (results/README.md section 14).
bash scripts/run_ink_look.sh
