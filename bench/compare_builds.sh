#!/usr/bin/env bash
# bench/compare_builds.sh: renders every scene of scenes/ and every benchmark scene with two
# builds of reyes and says, per image, whether the two are bit-identical (their pixels; the
# headers carry render times). For refactors that must not change what is rendered.
#
# usage: bench/compare_builds.sh [--res W H] [--conformance] OLD_PREFIX NEW_PREFIX [OUTDIR]
#   OLD_PREFIX, NEW_PREFIX  install-like folders holding bin/reyes (a build folder will do:
#                           build/ has bin/reyes and lib/reyes/procedurals); keep a copy of the
#                           old build's bin/ and lib/reyes/ before rebuilding
#   --res W H               resolution of every render (default 320 240: fast, and any change
#                           in dicing, shading or sampling still shows)
#   --conformance           also the Aqsis example scenes (bench/conformance.sh, once per build)
# The benchmark scenes are written by NEW_PREFIX/bin/reyes_bench --write-scenes --quick.
# Exit status 0 when every image is identical, 1 otherwise.
set -u

res_w=320
res_h=240
conformance=0
while [ $# -gt 0 ]; do
    case $1 in
        --res) res_w=$2; res_h=$3; shift 3 ;;
        --conformance) conformance=1; shift ;;
        -*) echo "compare_builds.sh: unknown option $1" >&2; exit 2 ;;
        *) break ;;
    esac
done
[ $# -ge 2 ] || { sed -n 2,15p "$0" >&2; exit 2; }
old=$(cd "$1" && pwd)
new=$(cd "$2" && pwd)
out=${3:-/tmp/compare_builds}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/.." && pwd)
for p in "$old" "$new"; do
    [ -x "$p/bin/reyes" ] || { echo "compare_builds.sh: no $p/bin/reyes" >&2; exit 2; }
done
imgcompare=$new/bin/imgcompare
rm -rf "$out"
mkdir -p "$out/ribs" "$out/old" "$out/new"
"$new/bin/reyes_bench" --write-scenes --quick --dir "$out/ribs" > /dev/null || exit 2

scenes=()
for f in "$repo"/scenes/*.rib "$out"/ribs/*.rib; do scenes+=("$f"); done

differ=0
printf '%-28s %8s %8s  %s\n' scene old_s new_s verdict
for rib in "${scenes[@]}"; do
    name=$(basename "$rib" .rib)
    case $rib in "$repo"/scenes/*) name=scenes_$name ;; *) name=bench_$name ;; esac
    times=()
    for side in old new; do
        prefix=$old
        [ $side = new ] && prefix=$new
        t0=$(date +%s.%N)
        # From the scene's folder, as a user would render it (relative archives, shaders).
        (cd "$(dirname "$rib")" && "$prefix/bin/reyes" --res "$res_w" "$res_h" \
            -o "$out/$side/$name.exr" "$(basename "$rib")") > "$out/$side/$name.log" 2>&1
        echo "exit $?" >> "$out/$side/$name.log"
        t1=$(date +%s.%N)
        times+=("$(echo "$t1 - $t0" | bc)")
    done
    # Every image the old build wrote for it (several frames: name.0001.exr, ...).
    verdict=
    images=0
    for a in "$out/old/$name.exr" "$out/old/$name".*.exr; do
        [ -f "$a" ] || continue
        images=$((images + 1))
        b=$out/new/$(basename "$a")
        if [ ! -f "$b" ]; then
            verdict="MISSING $(basename "$b")"
        elif ! "$imgcompare" --exact "$a" "$b" > "$out/$name.cmp" 2>&1; then
            verdict="DIFFERENT $(basename "$a") ($(head -1 "$out/$name.cmp"))"
        fi
    done
    if [ $images = 0 ]; then
        verdict="MISSING (no image from the old build)"
    elif [ -z "$verdict" ]; then
        verdict="identical"
        [ $images -gt 1 ] && verdict="identical ($images frames)"
    fi
    case $verdict in identical*) ;; *) differ=1 ;; esac
    if ! diff -q <(grep -v '^exit\|seconds\| s$' "$out/old/$name.log") \
                 <(grep -v '^exit\|seconds\| s$' "$out/new/$name.log") > /dev/null; then
        verdict="$verdict, messages differ"
    fi
    printf '%-28s %8.2f %8.2f  %s\n' "$name" "${times[0]}" "${times[1]}" "$verdict"
done

if [ $conformance = 1 ]; then
    for side in old new; do
        prefix=$old
        [ $side = new ] && prefix=$new
        REYES=$prefix/bin/reyes "$repo/bench/conformance.sh" "$out/conformance_$side" > /dev/null 2>&1
    done
    n=0
    bad=0
    while IFS= read -r -d '' a; do
        rel=${a#"$out/conformance_old/scratch/"}
        b=$out/conformance_new/scratch/$rel
        n=$((n + 1))
        if [ ! -f "$b" ] || ! "$imgcompare" --exact "$a" "$b" > /dev/null 2>&1; then
            echo "conformance $rel: DIFFERENT"
            bad=$((bad + 1))
        fi
    done < <(find "$out/conformance_old/scratch" -path '*/aqsis-output' -prune -o \
                  \( -name '*.tif' -o -name '*.exr' -o -name '*.png' \) -newer "$out/ribs" -print0)
    echo "conformance: $((n - bad)) of $n pictures identical"
    [ $bad = 0 ] || differ=1
fi
exit $differ
