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

# System libraries: libusb for open3d, Mesa EGL + llvmpipe for headless OpenGL (required);
# Xvfb for the viewer's tests (optional: without it those tests are skipped).
missing_packages() {
    for pkg in "$@"; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || echo "$pkg"
    done
}
apt_install() {  # apt_install PKG... ; returns non-zero when they cannot be installed here
    command -v apt-get >/dev/null || return 1
    local sudo=""
    if [ "$(id -u)" -ne 0 ]; then
        sudo="$(command -v sudo || true)"
        [ -n "$sudo" ] || return 1
    fi
    $sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "$@" >/dev/null
}
required=$(missing_packages libusb-1.0-0 libegl1 libgl1-mesa-dri)
if [ -n "$required" ]; then
    echo "setup: installing $required"
    if ! apt_install $required; then
        echo "setup: error: cannot install $required (needs apt-get and root or sudo); install them by hand" >&2
        exit 2
    fi
fi
optional=$(missing_packages xvfb)
if [ -n "$optional" ] && ! apt_install $optional; then
    echo "setup: warning: could not install $optional; the viewer's window tests will be skipped" >&2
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
