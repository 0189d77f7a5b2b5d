#!/usr/bin/env bash
# One-time set-up on Debian with Python 3.11: system libraries, virtual environment, pinned packages.
# Idempotent: re-running only installs what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-$(command -v python3.11 || command -v python3 || true)}"
if [ -z "$PYTHON" ] || ! "$PYTHON" -c 'import sys; assert sys.version_info[:2] == (3, 11)' 2>/dev/null; then
    echo "setup: error: Python 3.11 is required (set PYTHON=/path/to/python3.11)" >&2
    exit 2
fi

# System libraries: libusb for open3d, Mesa EGL + llvmpipe for headless OpenGL, Xvfb for the
# viewer's tests (a virtual screen; the viewer itself needs a real or virtual display).
missing=()
for pkg in libusb-1.0-0 libegl1 libgl1-mesa-dri xvfb; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
    if ! command -v apt-get >/dev/null; then
        echo "setup: error: missing system packages ${missing[*]} and no apt-get here; install them by hand" >&2
        exit 2
    fi
    if [ "$(id -u)" -ne 0 ]; then
        SUDO="$(command -v sudo || true)"
        if [ -z "$SUDO" ]; then
            echo "setup: error: missing ${missing[*]}; run as root or install them: apt-get install ${missing[*]}" >&2
            exit 2
        fi
    else
        SUDO=""
    fi
    echo "setup: installing ${missing[*]}"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
fi
stamp=.venv/.installed-$(sha256sum pyproject.toml | cut -c1-16)
if [ ! -f "$stamp" ]; then
    .venv/bin/pip install -q --upgrade pip
    .venv/bin/pip install -q -e '.[dev,viewer]'
    rm -f .venv/.installed-* && touch "$stamp"
fi
echo "setup: ready ($(.venv/bin/python -c 'import toolkit; print("toolkit", toolkit.__version__)'))"
