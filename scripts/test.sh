#!/usr/bin/env bash
# README command 2: set up (packages, build), then run the whole test suite through CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build --output-on-failure -j "$(nproc)" --timeout 900 "$@"
