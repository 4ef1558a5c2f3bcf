#!/usr/bin/env bash
# README command 1: set up (packages, build), then run the main job on the default scene.
# The renderer is the next issue; until it lands this reads and checks the scene.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
build/bin/reyes --parse-only --stats build/default-stats.json "${@:-scenes/default.rib}"
echo "render: scenes/default.rib read and checked (stats in build/default-stats.json)"
