#!/usr/bin/env bash
# Renders the book's Sibenik scene with the irradiance cache and prints the figures.
# Usage: [SAMPLES=n] bench/sibenik.sh [RESOLUTION [RIB-OPTIONS]]   (default 1000, 512 rays per
# record; run from the repository root, after a build). RIB-OPTIONS go in before the frame, e.g.
#   bench/sibenik.sh 500 'Option "icache" "string hitlight" ["vertex"]'
set -euo pipefail
cd "$(dirname "$0")/.."
res="${1:-1000}"
extra="${2:-}"
obj="../shared/scenes/sibenik/sibenik.obj"
[ -f "$obj" ] || { echo "sibenik.sh: $obj not found" >&2; exit 1; }
out=build/sibenik
mkdir -p "$out"
build/bin/obj2rib --surface indirectmatte --param samples "${SAMPLES:-512}" --param Ka 0 "$obj" > "$out/sibenik_geometry.rib"
{ printf '%s\n' "$extra"; sed "s/^Format 1000 1000 1/Format $res $res 1/" bench/sibenik_view.rib; } > "$out/sibenik.rib"
cd "$out"
/usr/bin/time -f "wall %e s, cpu %U+%S s, peak %M KiB" ../bin/reyes --stats stats.json sibenik.rib
python3 -c "import json; d=json.load(open('stats.json')); print('records', d['irradiance']['records'], 'prepass_s', d['time'].get('irradiance_prepass_s'), 'shadow rays', d['trace']['shadow_rays'], 'hemisphere rays', d['trace']['occlusion_rays'])"
