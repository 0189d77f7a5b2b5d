#!/usr/bin/env bash
# Runs every shipped experiment into results/<name>/ (resumable: re-running skips finished cells).
# Timed experiments run with one worker so frame times are not shared with another process.
set -euo pipefail
cd "$(dirname "$0")/.."
for name in demo thesis_table_4_1 catalogue remeshing_before_after speed_vs_accuracy renderer_upgrades; do
    .venv/bin/sumie run "experiments/$name.toml" --quiet
done
for name in thesis_figures stability; do
    .venv/bin/sumie run "experiments/$name.toml" --quiet --workers 2
done
