#!/usr/bin/env bash
# README command 1: set up (packages, build), then render the default scene to
# build/default.exr and build/default.png. With arguments, runs reyes with them instead, from
# the folder you are in.
set -euo pipefail
here=$(pwd)
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
scripts/setup.sh
if [ $# -gt 0 ]; then
    cd "$here"
    exec "$root/build/bin/reyes" "$@"
fi
cd build
bin/reyes --stats default-stats.json ../scenes/default.rib
echo "render: wrote build/default.exr and build/default.png (stats in build/default-stats.json)"
