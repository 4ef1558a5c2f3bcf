#!/usr/bin/env bash
# bench/temporal.sh: temporal irradiance caching (book chapter 6, docs/temporal.md) against a
# cache per frame, on the shots of scenes/temporal/make_shots.py at 256x256: wall time,
# hemispheres traced (records, and the future estimates of temporal caching), the error
# against a brute-force reference (mean over frames of the relative RMSE after 4x4 blocks)
# and the flicker F of exrdiff --flicker against the same reference.
#
# usage: bench/temporal.sh [--frames N] [--scenes "cube_in_box moving_light"]
#                          [--reference-rate R] [--keep-reference] [OUTDIR]
#   --frames N            the first N frames of each 100-frame shot (default 100)
#   --reference-rate R    ShadingRate of the brute-force reference (default 1; it takes about
#                         15 s a frame here at 1)
#   --keep-reference      reuse OUTDIR's reference frames when they are there
# Environment: REYES (default build/bin/reyes), EXRDIFF (default build/bin/exrdiff).
# Prints a table; timings are void while anything else runs on the machine.
set -u

frames=100
scenes="cube_in_box moving_light"
reference_rate=1
keep=0
while [ $# -gt 0 ]; do
    case $1 in
        --frames) frames=$2; shift 2 ;;
        --scenes) scenes=$2; shift 2 ;;
        --reference-rate) reference_rate=$2; shift 2 ;;
        --keep-reference) keep=1; shift ;;
        -*) echo "temporal.sh: unknown option $1" >&2; exit 2 ;;
        *) break ;;
    esac
done
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/.." && pwd)
out=${1:-/tmp/temporal_bench}
reyes=${REYES:-$repo/build/bin/reyes}
exrdiff=${EXRDIFF:-$repo/build/bin/exrdiff}
[ -x "$reyes" ] || { echo "temporal.sh: no $reyes (build first)" >&2; exit 2; }
mkdir -p "$out/scenes"
python3 "$repo/scenes/temporal/make_shots.py" --frames "$frames" --dir "$out/scenes" > /dev/null || exit 2

json() {  # json FILE KEY.PATH: a number from a --stats file (0 when absent)
    python3 - "$1" "$2" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
for k in sys.argv[2].split("."):
    d = d.get(k, 0) if isinstance(d, dict) else 0
print(d if d else 0)
EOF
}

render() {  # render SCENE VARIANT RIB
    local dir=$out/$1/$2
    rm -rf "$dir" && mkdir -p "$dir"
    (cd "$dir" && "$reyes" --stats stats.json "$3" > log.txt 2>&1) || { echo "temporal.sh: $1 $2 failed (see $dir/log.txt)" >&2; exit 1; }
}

error_of() {  # error_of SCENE VARIANT: the mean relative RMSE over the frames
    local sum=0 n=0 e
    for ((f = 1; f <= frames; ++f)); do
        local name
        name=$(printf "%s.%04d.exr" "$1" "$f")
        e=$("$exrdiff" --block 4 "$out/$1/$2/$name" "$out/$1/reference/$name" | sed -n 's/relative RMSE \([0-9.]*\).*/\1/p')
        sum=$(echo "$sum + $e" | bc -l)
        n=$((n + 1))
    done
    echo "scale=5; $sum / $n" | bc -l
}

flicker_of() {  # flicker_of SCENE VARIANT
    local images=() refs=()
    for ((f = 1; f <= frames; ++f)); do
        local name
        name=$(printf "%s.%04d.exr" "$1" "$f")
        images+=("$out/$1/$2/$name")
        refs+=("$out/$1/reference/$name")
    done
    "$exrdiff" --flicker "${images[@]}" -- "${refs[@]}" | sed -n 's/flicker F \([0-9.]*\).*/\1/p'
}

printf "%-14s %-10s %9s %9s %11s %9s %9s\n" scene caching seconds records hemispheres error flicker
for scene in $scenes; do
    rib=$out/scenes/$scene.rib
    sed 's/"float temporalaccuracy" \[[0-9.]*\]/"float temporalaccuracy" [0]/' "$rib" > "$out/scenes/$scene.perframe.rib"
    sed 's/"float temporalaccuracy" \[[0-9.]*\]/"float temporalaccuracy" [0]/; s/^ShadingRate .*/ShadingRate '"$reference_rate"'/; s/^Format \(.*\)/Format \1\nOption "icache" "int cache" [0]/' \
        "$rib" > "$out/scenes/$scene.reference.rib"
    last=$(printf "%s/%s/reference/%s.%04d.exr" "$out" "$scene" "$scene" "$frames")
    if [ "$keep" = 0 ] || [ ! -f "$last" ]; then render "$scene" reference "$out/scenes/$scene.reference.rib"; fi
    render "$scene" perframe "$out/scenes/$scene.perframe.rib"
    render "$scene" temporal "$rib"
    for variant in perframe temporal; do
        s=$out/$scene/$variant/stats.json
        seconds=$(json "$s" time.total_s)
        records=$(( $(json "$s" irradiance.records_made) + $(json "$s" temporal.records_made) ))
        hemispheres=$(( records + $(json "$s" temporal.future_estimates) ))
        printf "%-14s %-10s %9.2f %9d %11d %9s %9s\n" "$scene" "$variant" "$seconds" "$records" \
            "$hemispheres" "$(error_of "$scene" "$variant")" "$(flicker_of "$scene" "$variant")"
    done
done
