#!/usr/bin/env bash
# Full global illumination on the Cornell box of scenes/photons.rib (4 bounces): a photon map
# with final gathering through the irradiance cache (the scene as shipped), recursive caches
# per bounce (§4.3.2), and brute-force path tracing (every shading point its own hemisphere,
# bounces below the first by paths, §4.3.1) at a few ray counts, each against a converged
# path-traced reference: wall seconds and relative RMSE after 4x4 blocks (exrdiff).
# Usage: bench/photons.sh [RESOLUTION [REFERENCE_RAYS]]   (default 256 and 2048; after a build)
# The reference is rendered once per resolution and ray count and kept in build/photons/.
# The path tracer's time to the final gathering's error is interpolated from its runs
# (error ~ 1 / sqrt(rays), time ~ rays).
set -euo pipefail
cd "$(dirname "$0")/.."
res="${1:-256}"
refrays="${2:-2048}"
out=build/photons
mkdir -p "$out"
root="$(pwd)"
bin="$root/build/bin"
# A variant of the scene in $out/$1/: sed script $2 applied to photons.rib and its part.
variant() {
    mkdir -p "$out/$1/parts"
    sed -e "$2" scenes/parts/cornell_gi.rib > "$out/$1/parts/cornell_gi.rib"
    sed -e "$2" -e "s/\"photons.exr\"/\"$1.exr\"/" -e '/+photons.png/d' scenes/photons.rib \
        > "$out/$1/scene.rib"
}
# Paths: no photon map, no cache, every point its own hemisphere of $1 rays.
paths() {
    variant "paths$1" "/string globalmap/d; s/\"samples\" \[512\]/\"samples\" [$1]/; s/^Option \"icache\" \"int bounces\" \[4\]/Option \"icache\" \"int bounces\" [4] \"int cache\" [0] \"string secondary\" [\"pathtrace\"]/"
}
run() {  # variant -> seconds
    local t0 t1
    t0=$(date +%s.%N)
    (cd "$out/$1" && "$bin/reyes" --res "$res" "$res" --stats stats.json scene.rib > log.txt 2>&1)
    t1=$(date +%s.%N)
    echo "$t0 $t1" | awk '{printf "%.2f", $2 - $1}'
}
error() {  # variant -> relative RMSE (%)
    "$bin/exrdiff" --block 4 "$out/$1/$1.exr" "$out/reference_${res}_${refrays}.exr" |
        sed -n 's/.*(\([0-9.]*\)%).*/\1/p'
}
ref="$out/reference_${res}_${refrays}.exr"
if [ ! -f "$ref" ]; then
    paths "$refrays"
    echo "reference: paths, $refrays rays per point, $(run "paths$refrays") s"
    cp "$out/paths$refrays/paths$refrays.exr" "$ref"
fi
printf '%-34s %9s %9s\n' "Cornell box ${res}x$res, 4 bounces" "seconds" "error %"
fg_line=""
for rays in ${GATHER_RAYS:-512 1024}; do
    if [ "$rays" = 512 ]; then variant "gather$rays" ""; else
        variant "gather$rays" "s/\"samples\" \[512\]/\"samples\" [$rays]/"; fi
    t=$(run "gather$rays")
    e=$(error "gather$rays")
    pass=$(sed -n 's/.*"photon_pass_s": \([0-9.]*\).*/\1/p' "$out/gather$rays/stats.json" | head -1)
    printf '%-34s %9s %9s   (photon pass %.2f s)\n' "photons + gathering, $rays rays" "$t" "$e" "$pass"
    fg_line="$fg_line $rays $t $e"
done
variant caches "/string globalmap/d"
printf '%-34s %9s %9s\n' "recursive caches (4 levels)" "$(run caches)" "$(error caches)"
pt=""
for rays in 64 256; do
    paths "$rays"
    t=$(run "paths$rays")
    e=$(error "paths$rays")
    printf '%-34s %9s %9s\n' "path tracing, $rays rays per point" "$t" "$e"
    pt="$pt $t $e"
done
# Every error above holds the reference's own noise: e^2 = own^2 + ref^2, own ~ 1/sqrt(rays),
# so path tracing at 256 rays says ref = e256 / sqrt(1 + refrays / 256). The path tracer's
# rays to a gathering's own error follow from its own error at 256, its time from the line
# through its two runs.
echo "$pt $refrays $fg_line" | awk '{
    t64 = $1; t256 = $3; e256 = $4; R = $5;
    ref = e256 / sqrt(1 + R / 256); own256 = sqrt(e256 ^ 2 - ref ^ 2);
    slope = (t256 - t64) / 192;
    printf "the reference'"'"'s own error: about %.2f%%\n", ref;
    for (i = 6; i + 2 <= NF; i += 3) {
        own = sqrt($(i + 2) ^ 2 - ref ^ 2 > 0 ? $(i + 2) ^ 2 - ref ^ 2 : 0);
        if (own <= 0) continue;
        n = 256 * (own256 / own) ^ 2; t = t256 + slope * (n - 256);
        printf "gathering, %d rays: own error %.2f%%; path tracing to it: %.0f rays, about %.0f s: %.1fx\n",
               $i, own, n, t, t / $(i + 1);
    }}'
