#!/usr/bin/env bash
# Prepared GPU benchmark: runs unchanged on a machine with NVIDIA GPUs (headless EGL, no
# display). Frame times of the faithful and the full pipeline and of the ink preset (with their
# per-pass breakdown from GL timer queries) at 1024x768 and 3840x2160 for bunny, sphere-58082, bamboo and the 855k
# airplane, four frames on every device against llvmpipe's (scripts/cross_driver.py), then cells
# per second against the number of GPUs (one Dask worker per EGL device). Writes results/gpu/
# (OUT to change it).
# Not yet run on a GPU here (no machine was lent); QUICK=1 runs a small version on any machine.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${OUT:-results/gpu}"
S=.venv/bin/sumie
PY=.venv/bin/python
mkdir -p "$OUT"
FRAMES=200 SIZES="1024x768 3840x2160" MESHES="bunny sphere-58082 bamboo cartoon-airplane-855k"
if [ "${QUICK:-0}" = 1 ]; then FRAMES=3 SIZES="256x192" MESHES="bunny"; fi
FULL=(--set depth_prepass=true --set screen_edges=true --set bleed=2 --set granulation=0.5)

# EGL devices this machine exposes (the toolkit's own context, one per index until one fails).
DEVICES=$($PY scripts/cross_driver.py --list-devices)
echo "$DEVICES" > "$OUT/egl_devices.txt"
(command -v nvidia-smi >/dev/null && nvidia-smi -L || echo "nvidia-smi not found") > "$OUT/gpus.txt"

{
    echo "# sumie bench on $(head -1 "$OUT/egl_devices.txt" | cut -d' ' -f2-)"
    for size in $SIZES; do
        w="${size%x*}" h="${size#*x}"
        echo "## faithful $size"
        $S bench $MESHES --width "$w" --height "$h" --frames "$FRAMES" --warmup 10 --preset faithful
        echo "## full $size (faithful + ${FULL[*]}), per pass from GPU timer queries"
        $S bench $MESHES --width "$w" --height "$h" --frames "$FRAMES" --warmup 10 --preset faithful "${FULL[@]}" \
            --passes --record "$OUT/full-$size.json"
        echo "## ink preset $size, per pass from GPU timer queries"
        $S bench $MESHES --width "$w" --height "$h" --frames "$FRAMES" --warmup 10 --preset ink --passes \
            --record "$OUT/ink-$size.json"
    done
} | tee "$OUT/bench.md"

# The same frames on every device against llvmpipe's: does the look depend on the driver?
$PY scripts/cross_driver.py --out "$OUT/cross_driver"

GPUS=$(wc -l < "$OUT/egl_devices.txt")
$PY scripts/scaling.py --gpus "$GPUS" --repeats "$([ "${QUICK:-0}" = 1 ] && echo 1 || echo 3)" --out "$OUT/scaling"
