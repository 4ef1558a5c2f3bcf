#!/usr/bin/env bash
# bench/conformance.sh: renders Aqsis 1.8.4's example scenes with our renderer and compares the
# pictures with the ones Aqsis made (issue 20).
#
# usage: bench/conformance.sh [options] [OUTDIR]          (OUTDIR default /tmp/conformance)
#   --res W H        speed mode: render only bike.rib, deformation.rib and microbe.rib at W x H
#                    and compare wall time and peak memory with Aqsis's 1080p figures
#                    (env RES="W H" does the same)
#   --full           also render scenes Aqsis took more than 100 s for (env FULL=1)
#   --timeout S      seconds allowed a render (default 300; env TIMEOUT)
#   --filter REGEX   only folders whose path (e.g. features/shadows) matches (grep -E)
#   --threads N      reyes --threads N (default: reyes's own; env THREADS)
#   --procedurals    build each folder's *.cpp DynamicLoad procedurals (menger) first; Aqsis's
#                    run did not (its render.sh builds none), so its menger.tif is black
#
# The scenes are Aqsis's (GPL-2), read from $AQSIS_CONFORMANCE (default
# /work/shared/conformance/aqsis, see its README.md); nothing of them is part of this project.
# Each example folder is copied to OUTDIR/scratch/examples/<folder> (without its aqsis-output/)
# and what Aqsis's own render.sh / render_*.sh did there is done with our tools:
#   aqsl X.sl                 nothing: reyes compiles shaders from source when a scene names
#                             them; the scratch folder and Aqsis's shader folders are put on the
#                             shader search path by a prelude RIB read before each scene
#   teqser [opts] IN OUT      a one-line RIB, MakeTexture "IN" "OUT" swrap twrap filter sw tw,
#                             rendered by reyes (-bake inputs are skipped: reyes reads no bake files)
#   aqsis [opts] X.rib        reyes PRELUDE.rib X.rib, timed (wall seconds, peak RSS)
# Folders without a render script (the Blobby and point-based GI ones) render the RIBs that
# aqsis-times.tsv lists for them, in its order, as Aqsis did (the other RIBs there are archives,
# or were not rendered by Aqsis). With --procedurals a folder's *.cpp files (DynamicLoad
# procedurals: menger) are compiled against ribparse/c/ri.h into X.so first.
# Then every picture in the folder's aqsis-output/ is compared (bench/imgcompare) with the one
# of the same name our renders wrote in the scratch folder, and a table is printed:
# verdict ok when rmse8 <= 0.05 (8-bit RMS error / 255), DIFF above, MISSING when we wrote no
# such picture, SIZE when the sizes differ, CRASH / TIMEOUT when the render did, SKIP when not
# rendered. A picture counts for the last render that wrote it (as in Aqsis's folder).
#
# Results in OUTDIR: summary.txt (the table and notes), results.tsv, logs/<scene>.log (reyes's
# stderr), sidebyside/<folder>_<name>.png (ours | Aqsis | |difference| x4), scratch/ (the copies,
# with everything the renders wrote). Times are only meaningful on an otherwise idle machine.

set -u

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/.." && pwd)
aqsis=${AQSIS_CONFORMANCE:-/work/shared/conformance/aqsis}
reyes=${REYES:-$repo/build/bin/reyes}   # env REYES: another build's binary (bench/compare_builds.sh)
imgcompare=$repo/build/bin/imgcompare

out=/tmp/conformance
res=${RES:-}
full=${FULL:-0}
timeout_s=${TIMEOUT:-300}
threads=${THREADS:-}
filter=
procedurals=0
slow_s=100          # Aqsis seconds above which a scene is skipped unless --full
ok_rmse=0.05        # rmse8 at or below which a picture is "ok"

die() { echo "conformance.sh: $*" >&2; exit 2; }

while [ $# -gt 0 ]; do
    case $1 in
        --res) [ $# -ge 3 ] || die "--res needs W H"; res="$2 $3"; shift 3 ;;
        --full) full=1; shift ;;
        --timeout) timeout_s=$2; shift 2 ;;
        --filter) filter=$2; shift 2 ;;
        --threads) threads=$2; shift 2 ;;
        --procedurals) procedurals=1; shift ;;
        -h|--help) sed -n '2,/^$/s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"; exit 0 ;;
        -*) die "unknown option $1 (see --help)" ;;
        *) out=$1; shift ;;
    esac
done

[ -d "$aqsis/examples" ] || die "no $aqsis/examples (set AQSIS_CONFORMANCE)"
[ -x "$reyes" ] || die "no $reyes (build the project first)"
[ -x "$imgcompare" ] || die "no $imgcompare (cmake --build build --target imgcompare)"
[ -x /usr/bin/time ] || die "needs GNU time (/usr/bin/time)"
if [ -n "$res" ]; then
    read -r res_w res_h <<<"$res"
    [[ "$res_w" =~ ^[0-9]+$ && "$res_h" =~ ^[0-9]+$ ]] || die "bad resolution \"$res\""
fi

mkdir -p "$out"
out=$(cd "$out" && pwd)
scratch=$out/scratch
logs=$out/logs
sbs=$out/sidebyside
[ -d "$scratch" ] && chmod -R u+w "$scratch"   # the copies keep the read-only modes of the originals
rm -rf "$scratch" "$logs" "$sbs"
mkdir -p "$scratch/examples" "$logs" "$sbs"
# Aqsis's scenes reach its shader library as ../../../shaders from their folder: the same
# layout in the scratch area (a link, nothing copied).
ln -s "$aqsis/shaders" "$scratch/shaders"

renders=$out/renders.tsv      # one line per render: folder rib rc errors warnings wall rss status
: >"$renders"
notes=()                      # lines printed under the table
declare -A writer             # "folder/picture" -> the RIB whose render last wrote it

tag_of() { echo "${1//\//_}"; }                   # features/shadows -> features_shadows
aqsis_time() {                                    # folder rib -> Aqsis's wall seconds, or ""
    awk -F'\t' -v f="$1" -v r="$2" '$1 == f && $2 == r { print $4 }' "$aqsis/aqsis-times.tsv"
}

# Copies a folder to the scratch area, writes its prelude RIB, builds its procedurals if asked.
prepare_folder() {
    local rel=$1 src=$aqsis/examples/$1 dst=$scratch/examples/$1 tag
    tag=$(tag_of "$rel")
    mkdir -p "$dst"
    tar -C "$src" --exclude=./aqsis-output -cf - . | tar -C "$dst" -xf -
    chmod -R u+w "$dst"   # the originals are read-only; renders write beside the RIBs
    local s=$aqsis/shaders
    cat >"$logs/$tag.prelude.rib" <<EOF
Option "searchpath" "shader" ["$dst:$s/surface:$s/displacement:$s/light:$s/imager:$s/volume:@"]
Option "searchpath" "texture" ["$dst:&"]
Option "searchpath" "archive" ["$dst:&"]
Option "searchpath" "procedural" ["$dst:&"]
EOF
    local cpp
    [ "$procedurals" = 1 ] || return 0
    for cpp in "$dst"/*.cpp; do
        [ -e "$cpp" ] || continue
        if c++ -shared -fPIC -O2 -I "$repo/ribparse/c" -DAQSIS_EXPORT= "$cpp" -o "${cpp%.cpp}.so" \
            >"$logs/$tag.$(basename "$cpp").log" 2>&1; then
            notes+=("$rel: built procedural $(basename "${cpp%.cpp}").so")
        else
            notes+=("$rel: procedural $(basename "$cpp") failed to build (see logs)")
        fi
    done
}

# Runs reyes on the folder's prelude and the given RIB in the scratch folder, timed, and records
# the result and the files it wrote. usage: render REL RIB [reyes options...]
render() {
    local rel=$1 rib=$2
    shift 2
    local dir=$scratch/examples/$rel tag log tfile marker rc wall rss status errors warnings f prelude
    prelude=$logs/$(tag_of "$rel").prelude.rib
    tag=$(tag_of "$rel")_${rib%.rib}
    log=$logs/$tag.log
    tfile=$logs/$tag.time
    marker=$logs/$tag.start
    if [ ! -f "$dir/$rib" ]; then
        printf '%s\t%s\t-\t-\t-\t-\t-\tNORIB\n' "$rel" "$rib" >>"$renders"
        notes+=("$rel/$rib: no such RIB (Aqsis's run failed too: its exit status 3)")
        return
    fi
    local args=()
    [ -n "$threads" ] && args+=(--threads "$threads")
    touch "$marker"
    sleep 0.01   # later files get a later modification time than the marker
    (cd "$dir" && /usr/bin/time -f "%e %M" -o "$tfile" timeout -k 10 "$timeout_s" \
        "$reyes" "${args[@]}" "$@" "$prelude" "$rib") >"$log" 2>&1 </dev/null
    rc=$?
    read -r wall rss < <(tail -n 1 "$tfile" 2>/dev/null)
    wall=${wall:--}
    rss=${rss:--}
    if [ "$rc" = 124 ] || { [ "$rc" = 137 ] && awk -v w="$wall" -v t="$timeout_s" 'BEGIN { exit !(w + 1 >= t) }'; }; then
        status=TIMEOUT
    elif [ "$rc" -ge 128 ]; then
        status="CRASH(sig$((rc - 128)))"
    else
        status=rendered
    fi
    errors=$(grep -c ': error: ' "$log")
    warnings=$(grep -c ': warning: ' "$log")
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$rel" "$rib" "$rc" "$errors" "$warnings" "$wall" "$rss" \
        "$status" >>"$renders"
    while IFS= read -r f; do
        writer["$rel/${f#./}"]=$rib
    done < <(cd "$dir" && find . -type f -newer "$marker")
}

# teqser [options] IN OUT as a MakeTexture RIB rendered by reyes (see teqser's own defaults:
# black wrap, box filter, width 1).
teqser() {
    local rel=$1
    shift
    local swrap=black twrap=black wrap='' filter=box swidth=1 twidth=1 width='' bake='' files=() a rib
    for a in "$@"; do
        case $a in
            -wrap=*|-mode=*) wrap=${a#*=} ;;
            -swrap=*|-smode=*) swrap=${a#*=} ;;
            -twrap=*|-tmode=*) twrap=${a#*=} ;;
            -filter=*) filter=${a#*=} ;;
            -width=*|-filterwidth=*) width=${a#*=} ;;
            -swidth=*|-sfilterwidth=*) swidth=${a#*=} ;;
            -twidth=*|-tfilterwidth=*) twidth=${a#*=} ;;
            -bake=*) bake=${a#*=} ;;
            -envcube|-envlatl|-shadow) notes+=("$rel: teqser $a not translated; skipped"); return ;;
            -*) ;;   # compression, quality, resize, verbose: no effect on the picture
            *) files+=("$a") ;;
        esac
    done
    [ -n "$wrap" ] && swrap=$wrap twrap=$wrap
    [ -n "$width" ] && swidth=$width twidth=$width
    if [ ${#files[@]} -ne 2 ]; then
        notes+=("$rel: teqser $*: expected IN OUT; skipped")
        return
    fi
    if [ -n "$bake" ]; then
        notes+=("$rel: teqser -bake=$bake ${files[0]} -> ${files[1]}: bake files not supported; skipped")
        return
    fi
    rib=teqser_$(basename "${files[1]}").rib
    printf 'MakeTexture "%s" "%s" "%s" "%s" "%s" %s %s\n' "${files[0]}" "${files[1]}" "$swrap" "$twrap" \
        "$filter" "$swidth" "$twidth" >"$scratch/examples/$rel/$rib"
    render "$rel" "$rib"
    notes+=("$rel: teqser $* -> $(cat "$scratch/examples/$rel/$rib") (exit $(tail -n 1 "$renders" | cut -f3))")
}

# Does what one of Aqsis's render scripts does, line by line (only aqsl, teqser and aqsis lines
# mean anything; quotes are dropped: none of the names holds a space).
run_script() {
    local rel=$1 script=$2 line words t
    while IFS= read -r line || [ -n "$line" ]; do
        line=${line//\"/}
        read -r -a words <<<"$line"
        [ ${#words[@]} -gt 0 ] || continue
        case ${words[0]} in
            aqsl) ;;
            teqser) teqser "$rel" "${words[@]:1}" ;;
            aqsis)
                local rib=${words[-1]}
                t=$(aqsis_time "$rel" "$rib")
                if [ "$full" != 1 ] && [ -n "$t" ] && awk -v t="$t" -v s="$slow_s" 'BEGIN { exit !(t > s) }'; then
                    printf '%s\t%s\t-\t-\t-\t-\t-\tSKIP\n' "$rel" "$rib" >>"$renders"
                else
                    render "$rel" "$rib"
                fi
                ;;
        esac
    done <"$script"
}

# ---- speed mode: three scenes at the given resolution against Aqsis's 1080p figures ---------
if [ -n "$res" ]; then
    echo "conformance.sh: ${res_w}x${res_h}, timeout ${timeout_s}s, results in $out"
    # scene, Aqsis wall seconds and peak RSS MB at 1920x1080 (the README beside the scenes)
    speed_scenes=("features/archives bike.rib 4.46 52.7"
                  "features/motionblur deformation.rib 7.61 135.8"
                  "scenes/microbe microbe.rib 39.23 78.4")
    {
        printf '%-38s %9s %9s %10s %10s %8s %8s\n' scene "ours s" "ours MB" "Aqsis s" "Aqsis MB" "s ratio" "MB ratio"
        sum_ours=0 sum_aq=0
        for entry in "${speed_scenes[@]}"; do
            read -r rel rib aq_s aq_mb <<<"$entry"
            prepare_folder "$rel"
            render "$rel" "$rib" --res "$res_w" "$res_h"
            IFS=$'\t' read -r _ _ rc _ _ wall rss status < <(tail -n 1 "$renders")
            mb=$(awk -v k="$rss" 'BEGIN { if (k == "-") print "-"; else printf "%.1f", k / 1024 }')
            label="$rel/$rib"
            [ "$status" != rendered ] && label="$label ($status)"
            [ "$rc" != 0 ] && [ "$status" = rendered ] && label="$label (exit $rc)"
            awk -v l="$label" -v w="$wall" -v m="$mb" -v as="$aq_s" -v am="$aq_mb" 'BEGIN {
                printf "%-38s %9s %9s %10.2f %10.1f %8s %8s\n", l, w, m, as, am,
                    (w == "-" ? "-" : sprintf("%.2f", w / as)), (m == "-" ? "-" : sprintf("%.2f", m / am)) }'
            sum_ours=$(awk -v a="$sum_ours" -v b="$wall" 'BEGIN { print (b == "-") ? a : a + b }')
            sum_aq=$(awk -v a="$sum_aq" -v b="$aq_s" 'BEGIN { print a + b }')
        done
        awk -v o="$sum_ours" -v a="$sum_aq" 'BEGIN {
            printf "%-38s %9.2f %9s %10.2f %10s %8.2f\n", "sum", o, "", a, "", o / a }'
        echo "(wall seconds and peak RSS from /usr/bin/time; MB = KB/1024; ratio = ours / Aqsis)"
    } | tee "$out/summary.txt"
    exit 0
fi

# ---- conformance mode: every example folder --------------------------------------------------
echo "conformance.sh: timeout ${timeout_s}s, results in $out (times are meaningful only on an idle machine)"
folders=()
while IFS= read -r d; do
    rel=${d#"$aqsis/examples/"}
    [ -n "$filter" ] && ! grep -qE -- "$filter" <<<"$rel" && continue
    folders+=("$rel")
done < <(find "$aqsis/examples" -type d -name aqsis-output -printf '%h\n' | sort)
# Folders with a render script but no pictures (subdivision: its RIB is missing) run too.
while IFS= read -r d; do
    rel=${d#"$aqsis/examples/"}
    [ -n "$filter" ] && ! grep -qE -- "$filter" <<<"$rel" && continue
    [ -d "$d/aqsis-output" ] || folders+=("$rel")
done < <(find "$aqsis/examples" -name 'render*.sh' -printf '%h\n' | sort -u)

for rel in "${folders[@]}"; do
    echo "  $rel"
    prepare_folder "$rel"
    src=$aqsis/examples/$rel
    scripts=()
    [ -f "$src/render.sh" ] && scripts+=("$src/render.sh")
    for s in "$src"/render_*.sh; do [ -f "$s" ] && scripts+=("$s"); done
    if [ ${#scripts[@]} -gt 0 ]; then
        for s in "${scripts[@]}"; do run_script "$rel" "$s"; done
    else
        # Aqsis ran `aqsis -nc FILE.rib` for each RIB it lists for the folder: the same as a script.
        listed=$logs/$(tag_of "$rel").script
        awk -F'\t' -v f="$rel" '$1 == f { print "aqsis " $2 }' "$aqsis/aqsis-times.tsv" >"$listed"
        run_script "$rel" "$listed"
    fi
done

# ---- compare the pictures --------------------------------------------------------------------
results=$out/results.tsv
printf 'folder\trib\texit\terrors\twarnings\tours_s\tours_rss_kb\taqsis_s\timage\trmse8\trelrmse\tverdict\n' >"$results"

# One table row (and results.tsv line) per picture; a render with none of Aqsis's pictures gets
# a row of its own with image "-".
compare_row() {  # folder rib rc errors warnings wall rss status image
    local rel=$1 rib=$2 rc=$3 errors=$4 warnings=$5 wall=$6 rss=$7 status=$8 image=$9
    local aq rmse=- rel_rmse=- verdict ours ext line
    aq=$(aqsis_time "$rel" "$rib")
    aq=${aq:--}
    if [ "$image" = - ]; then
        verdict=-
    else
        ours=
        for ext in "" .tif .tiff .exr .png; do   # the same name, else the same stem
            local cand=$scratch/examples/$rel/$image
            [ -n "$ext" ] && cand=$scratch/examples/$rel/${image%.*}$ext
            [ -f "$cand" ] && { ours=$cand; break; }
        done
        if [ -z "$ours" ]; then
            verdict=MISSING
        else
            line=$("$imgcompare" --side-by-side "$sbs/$(tag_of "$rel")_${image%.*}.png" "$ours" \
                "$aqsis/examples/$rel/aqsis-output/$image" 2>&1)
            case $? in
                0) read -r _ rmse _ rel_rmse _ <<<"$line"
                   verdict=$(awk -v e="$rmse" -v t="$ok_rmse" 'BEGIN { print (e <= t) ? "ok" : "DIFF" }') ;;
                3) verdict=SIZE; notes+=("$rel/$image: $line") ;;
                *) verdict=UNREADABLE; notes+=("$rel/$image: $line") ;;
            esac
        fi
    fi
    case $status in
        TIMEOUT|CRASH*|SKIP|NORIB) verdict=$status ;;
    esac
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$rel" "$rib" "$rc" "$errors" "$warnings" \
        "$wall" "$rss" "$aq" "$image" "$rmse" "$rel_rmse" "$verdict" >>"$results"
}

# Which render each of Aqsis's pictures belongs to: the last that wrote it, else (we wrote no such
# picture) the last whose RIB names it in a Display.
declare -A owner
while IFS=$'\t' read -r rel rib _; do
    for p in "$aqsis/examples/$rel"/aqsis-output/*; do
        [ -f "$p" ] || continue
        image=$(basename "$p")
        if [ -n "${writer["$rel/$image"]:-}" ]; then
            owner["$rel/$image"]=${writer["$rel/$image"]}
        elif grep -q "\"+\{0,1\}$image\"" "$scratch/examples/$rel/$rib" 2>/dev/null; then
            owner["$rel/$image"]=$rib
        fi
    done
done <"$renders"
declare -A claimed   # pictures given a row
while IFS=$'\t' read -r rel rib rc errors warnings wall rss status; do
    [[ $rib == teqser_* ]] && continue
    n=0
    for p in "$aqsis/examples/$rel"/aqsis-output/*; do
        [ -f "$p" ] || continue
        image=$(basename "$p")
        [ "${owner["$rel/$image"]:-}" = "$rib" ] || continue
        [ -n "${claimed["$rel/$image"]:-}" ] && continue
        claimed["$rel/$image"]=1
        compare_row "$rel" "$rib" "$rc" "$errors" "$warnings" "$wall" "$rss" "$status" "$image"
        n=$((n + 1))
    done
    [ $n -eq 0 ] && compare_row "$rel" "$rib" "$rc" "$errors" "$warnings" "$wall" "$rss" "$status" -
done <"$renders"
# Aqsis pictures no render of ours accounts for.
for rel in "${folders[@]}"; do
    for p in "$aqsis/examples/$rel"/aqsis-output/*; do
        [ -f "$p" ] || continue
        image=$(basename "$p")
        [ -n "${claimed["$rel/$image"]:-}" ] && continue
        compare_row "$rel" "?" - - - - - none "$image"
    done
done

# ---- the table -------------------------------------------------------------------------------
{
    printf '%-46s %5s %4s %5s %8s %8s %-22s %8s %8s %s\n' scene exit err warn "ours s" "Aqsis s" image rmse8 \
        relrmse verdict
    tail -n +2 "$results" | while IFS=$'\t' read -r rel rib rc errors warnings wall rss aq image rmse rel_rmse verdict; do
        printf '%-46s %5s %4s %5s %8s %8s %-22s %8s %8s %s\n' "$rel/$rib" "$rc" "$errors" "$warnings" "$wall" \
            "$aq" "$image" "$rmse" "$rel_rmse" "$verdict"
    done
    echo
    awk -F'\t' 'NR > 1 && $9 != "-" { n++; c[$12]++ } END {
        printf "%d pictures:", n; for (v in c) printf " %s %d", v, c[v]; printf "\n" }' "$results"
    echo "(ok: rmse8 <= $ok_rmse; rmse8 = 8-bit RMS error / 255; relrmse relative to Aqsis's mean;"
    echo " times in wall seconds, ours on this machine now; logs in $logs, side-by-side PNGs in $sbs)"
    for n in "${notes[@]}"; do echo "note: $n"; done
} | tee "$out/summary.txt"
