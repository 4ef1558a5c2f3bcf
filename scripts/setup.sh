#!/usr/bin/env bash
# Installs the Debian 12 packages the build needs (only the missing ones), then configures and
# builds into build/. Safe to run again: with nothing to do it takes a second or two.
# Usage: scripts/setup.sh            (as root, or as a user with sudo, when packages are missing)
set -euo pipefail
cd "$(dirname "$0")/.."

# The package list of ../shared/docs/deps.md, plus ninja-build (fast no-op rebuilds) and
# libpng/libtiff for the PNG and TIFF display drivers, libjpeg for JPEG textures, git and
# clang-format for the source checks (scripts/check_format.sh), and Slurm with munge for the
# farm's tests (a one-node cluster they start themselves: tests/farm/farm_test.sh).
packages=(
    build-essential cmake pkg-config ninja-build
    libembree-dev libtbb-dev libosd-dev libopenexr-dev libimath-dev libopencolorio-dev
    libglm-dev catch2 zlib1g-dev libpng-dev libtiff-dev libjpeg-dev
    libegl-dev libgl-dev libopengl-dev libegl-mesa0 libgl1-mesa-dri
    git clang-format
    slurm-wlm munge
)

missing=()
for p in "${packages[@]}"; do
    status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
    [ "$status" = "installed" ] || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing ${missing[*]}"
    sudo=""
    if [ "$(id -u)" -ne 0 ]; then
        if command -v sudo >/dev/null 2>&1; then sudo="sudo"; else
            echo "setup: error: missing packages (${missing[*]}) and not root; run as root" >&2
            exit 1
        fi
    fi
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get update -qq
    $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if [ ! -f build/CMakeCache.txt ]; then
    cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build build -j "$(nproc)"
