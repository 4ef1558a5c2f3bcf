#!/usr/bin/env bash
# bench/farm.sh [FRAMES [RES]]: a shot of FRAMES (default 48) frames of the farm test's cube
# in a box at RES x RES (default 128), temporal caching on, rendered
#   1. in one process: reyes shot.rib (both cores);
#   2. on a one-node Slurm cluster started here: reyes-submit --engine slurm --threads 1
#      (2 tasks at a time on 2 cores), one frame per task, then 4 frames per task;
#   3. on the local engine, the same way.
# Prints wall times and the overhead per task: (wall x tasks at once - the frames' own render
# seconds - the record pass's) / tasks. Checks every farm image against the single-process
# one (bit-identical pixels).
set -uo pipefail
frames=${1:-48}
res=${2:-128}
root=$(cd "$(dirname "$0")/.." && pwd)
bin=$root/build/bin
work=$(mktemp -d /tmp/reyes-farm-bench.XXXXXX)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; rm -rf "$work"' EXIT
source "$root/tests/farm/slurm_cluster.sh"
start_slurm_cluster "$work/slurm" >/dev/null || exit 1
"$root/tests/farm/make_shot.sh" "$frames" > "$work/shot.rib"
now() { date +%s.%N; }
mkdir -p "$work/one"
t0=$(now)
(cd "$work/one" && "$bin/reyes" --res "$res" "$res" ../shot.rib) || exit 1
single=$(echo "$(now) - $t0" | bc)
printf '%-34s %8.2f s\n' "one process (reyes shot.rib)" "$single"
for engine in slurm local; do
    for chunk in 1 4; do
        d="$work/$engine.$chunk"
        mkdir -p "$d"
        t0=$(now)
        (cd "$d" && "$bin/reyes-submit" --engine "$engine" --threads 1 --chunk "$chunk" --res "$res" "$res" \
            --wait ../shot.rib > submit.out) || { cat "$d/submit.out"; exit 1; }
        wall=$(echo "$(now) - $t0" | bc)
        tasks=$(( (frames + chunk - 1) / chunk ))
        render=$(cat "$d"/shot.farm/state/frame.*.done | sed -n 's/^seconds=//p' | paste -sd+ | bc)
        pass=$(sed -n 's/^seconds=//p' "$d/shot.farm/state/icache.done")
        over=$(echo "($wall * 2 - $render - $pass) / ($tasks + 1)" | bc -l)
        for f in "$work"/one/*.exr; do
            "$bin/exrdiff" --exact "$f" "$d/$(basename "$f")" > /dev/null || { echo "$f differs"; exit 1; }
        done
        printf '%-34s %8.2f s  (%.2fx; %d tasks; frames %.2f s, record pass %.2f s; overhead %.3f s per task)\n' \
            "$engine, 2 tasks at once, chunk $chunk" "$wall" "$(echo "$single / $wall" | bc -l)" "$tasks" \
            "$render" "$pass" "$over"
    done
done
echo "all farm images bit-identical to the single-process render"
