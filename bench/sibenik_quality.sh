#!/usr/bin/env bash
# The error of the irradiance cache on the book's Sibenik scene: indirect light alone
# (tests/support/shaders/indirectonly.sl), cached, against every shading point sampling its own
# hemisphere with the same rays ("maxerror" 0), as relative RMSE after 4x4 block averaging.
# Usage: [SAMPLES=n] bench/sibenik_quality.sh [RESOLUTION [RIB-OPTIONS]]   (default 200, 512 rays
# per record; after a build; the reference always samples 512 rays per point)
# The reference is rendered once per resolution and kept in build/sibenik/.
set -euo pipefail
cd "$(dirname "$0")/.."
res="${1:-200}"
extra="${2:-}"
obj="../shared/scenes/sibenik/sibenik.obj"
[ -f "$obj" ] || { echo "sibenik_quality.sh: $obj not found" >&2; exit 1; }
out=build/sibenik
mkdir -p "$out"
shaders="$(pwd)/tests/support/shaders"
scene() {  # geometry file, image, extra options
    { printf 'Option "searchpath" "shader" ["%s:@"]\n%s\n' "$shaders" "$3"
      sed -e "s/^Format 1000 1000 1/Format $res $res 1/" -e "s/sibenik_geometry.rib/$1/" \
          -e "s/\"sibenik.exr\"/\"$2\"/" -e '/+sibenik.png/d' bench/sibenik_view.rib; }
}
# CROP="x0 x1 y0 y1" (CropWindow fractions): the reference covers that window alone (at
# high resolutions a whole one takes hours); the cached image is rendered whole and compared
# there.
crop="${CROP:-}"
ref="quality_ref_$res.exr"
cropline=""
if [ -n "$crop" ]; then
    ref="quality_ref_${res}_crop_$(echo "$crop" | tr ' ' '_').exr"
    cropline="CropWindow $crop"
fi
if [ ! -f "$out/$ref" ]; then
    build/bin/obj2rib --surface indirectonly --param samples 512 --param maxerror 0 "$obj" \
        > "$out/quality_ref_geometry.rib"
    scene quality_ref_geometry.rib "$ref" "$cropline" > "$out/quality_ref.rib"
    (cd "$out" && /usr/bin/time -f "reference: wall %e s" ../bin/reyes quality_ref.rib)
fi
build/bin/obj2rib --surface indirectonly --param samples "${SAMPLES:-512}" "$obj" > "$out/quality_geometry.rib"
scene quality_geometry.rib quality.exr "$extra" > "$out/quality.rib"
(cd "$out" && /usr/bin/time -f "cached: wall %e s" ../bin/reyes --stats quality_stats.json quality.rib)
python3 -c "import json; d=json.load(open('$out/quality_stats.json')); print('records', d['irradiance']['records'])"
build/bin/exrdiff --block 4 "$out/quality.exr" "$out/$ref"
