#!/usr/bin/env bash
# The farm's workflow end to end, on one engine: farm_test.sh local|slurm BIN_DIR
#  1. a 12-frame shot with temporal caching, submitted in chunks of 3 and waited for: every
#     image bit-identical (pixels) to `reyes shot.rib` in one process;
#  2. --status and --resume once done; outputs deleted afterwards are the only frames resumed;
#  3. a shot cancelled while rendering leaves no partial image or temporary file, and
#     --resume finishes it with the same images;
#  4. a frame made to fail (a missing archive) is reported by --wait's exit code and --status.
# For slurm it starts munged, slurmctld and slurmd of its own (a generated configuration in a
# temporary folder, its own ports), stopped by their pids at the end, also on failure.
set -uo pipefail
engine=$1
bin=$(cd "$2" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d /tmp/reyes-farm-test.XXXXXX)
pids=()
fail() { echo "FAIL: $*"; exit 1; }
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
    sleep 0.5
    for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
    rm -rf "$work"
}
trap cleanup EXIT

if [ "$engine" = slurm ]; then
    source "$here/slurm_cluster.sh"
    start_slurm_cluster "$work/slurm" || fail "no cluster"
fi

submit() { "$bin/reyes-submit" --engine "$engine" "$@"; }
same() {  # same DIR_A DIR_B FRAMES...: each frame's image bit-identical in both
    local a=$1 b=$2; shift 2
    for f in "$@"; do
        n=$(printf %04d "$f")
        "$bin/exrdiff" --exact "$a/shot.$n.exr" "$b/shot.$n.exr" >/dev/null || fail "frame $f differs ($a, $b)"
    done
}

# 0. Bad input: clear errors, exit 2, nothing submitted.
mkdir -p "$work/bad-input"
cd "$work"
"$bin/reyes-submit" --status "$work/nowhere" 2> err.txt; [ $? = 2 ] && grep -q "not a reyes-submit job folder" err.txt || fail "--status of no job folder"
printf 'version=1\nengine=pbs\n' > "$work/bad-input/job.conf"
"$bin/reyes-submit" --resume "$work/bad-input" 2> err.txt; [ $? = 2 ] && grep -q "unknown engine 'pbs'" err.txt || fail "a job.conf's unknown engine"
"$bin/reyes-submit" --engine "$engine" --chunk 0 x.rib 2> err.txt; [ $? = 2 ] && grep -q "at least 1" err.txt || fail "--chunk 0"
"$bin/reyes-submit" --engine "$engine" "$work/missing.rib" 2> err.txt; [ $? = 2 ] && grep -q "no such file" err.txt || fail "a missing shot"
rm -f err.txt

# 1. A shot with temporal caching, in chunks of 3.
mkdir -p "$work/one" "$work/farm"
"$here/make_shot.sh" 12 > "$work/shot.rib"
(cd "$work/one" && "$bin/reyes" ../shot.rib) || fail "the single-process render failed"
cd "$work/farm"
submit --chunk 3 --threads 1 --wait ../shot.rib > submit.out || { cat submit.out; fail "submit --wait failed"; }
grep -q "12/12 frames done, 0 running, 0 failed, 0 pending; record pass done" submit.out || { cat submit.out; fail "not all done"; }
same "$work/one" . $(seq 12)
[ -s shot.farm/shot.tcache ] || fail "no shot cache"
for f in $(seq 12); do [ -s "shot.farm/stats/frame.$f.json" ] && [ -s "shot.farm/logs/frame.$f.log" ] || fail "frame $f has no stats or log"; done
echo "0: bad input refused; 1: 12 frames in chunks of 3 identical to the single-process render"

# 2. Status, resume with nothing to do, resume of deleted outputs only.
"$bin/reyes-submit" --status shot.farm > status.out || fail "--status of a finished shot failed"
grep -q "12/12 frames done" status.out || fail "--status: $(cat status.out)"
"$bin/reyes-submit" --resume shot.farm | grep -q "nothing to submit" || fail "resume of a finished shot submitted something"
rm shot.0005.exr shot.0011.exr
cp shot.farm/state/frame.4.done before4
"$bin/reyes-submit" --status shot.farm | grep -q "frame 5: pending" || fail "a deleted output is not pending"
"$bin/reyes-submit" --resume shot.farm --wait > resume.out || { cat resume.out; fail "resume failed"; }
grep -q "2 task(s) submitted" resume.out || { cat resume.out; fail "resume did not submit the two chunks"; }
grep -q "frame 4 is done already; skipped" shot.farm/logs/task.frames.1.log || fail "resume rendered a done frame"
cmp -s before4 shot.farm/state/frame.4.done || fail "frame 4 rendered again"
same "$work/one" . 5 11
echo "2: status, resume of a done shot, resume of two deleted frames"

# 3. Cancel while rendering, then resume.
mkdir -p "$work/big-one" "$work/big"
(cd "$work/big-one" && "$bin/reyes" --res 400 400 --frames 1-6 ../shot.rib) || fail "the reference render failed"
cd "$work/big"
submit --res 400 400 --frames 1-6 --chunk 6 --threads 1 ../shot.rib > submit.out || fail "submit failed"
# (frame 1 done, frame 2 being rendered: the cancel comes in the middle of writing it)
for _ in $(seq 1200); do [ -e shot.farm/state/frame.2.running ] && break; sleep 0.05; done
[ -e shot.farm/state/frame.2.running ] || fail "frame 2 never started"
sleep 0.1
"$bin/reyes-submit" --cancel shot.farm > cancel.out || fail "cancel failed"
sleep 1
"$bin/reyes-submit" --status shot.farm > status.out
grep -q "6/6 frames done" status.out && fail "the cancel came too late to test anything"
ls | grep -q '\.tmp' && fail "a temporary file is left: $(ls)"
for f in shot.*.exr; do
    n=${f#shot.}; n=${n%.exr}
    "$bin/exrdiff" --exact "$f" "$work/big-one/$f" >/dev/null || fail "$f is partial or wrong after the cancel"
done
"$bin/reyes-submit" --resume shot.farm --wait > resume.out || { cat resume.out status.out; fail "resume after cancel failed"; }
same "$work/big-one" . $(seq 6)
echo "3: cancelled while rendering ($(grep -o '[0-9]*/6 frames done' status.out)); no partial files; resumed identical"

# 4. A frame that fails.
mkdir -p "$work/bad"
cd "$work/bad"
TEMPORAL=0 MISSING_AT=3 "$here/make_shot.sh" 4 > shot.rib
submit --chunk 2 --wait shot.rib > submit.out && fail "--wait exited 0 with a failed frame"
"$bin/reyes-submit" --status shot.farm > status.out && fail "--status exited 0 with a failed frame"
grep -q "3/4 frames done, 0 running, 1 failed" status.out || { cat status.out; fail "the failure is not counted"; }
grep -q "frame 3: failed: reyes exited with 1, see .*frame.3.log" status.out || { cat status.out; fail "frame 3's failure not reported"; }
grep -q "no-such-archive" shot.farm/logs/frame.3.log || fail "frame 3's log does not say why"
echo "4: a failed frame reported by --wait and --status"
# 5. A shared cache without temporal caching: cache tasks per chunk, their merge, the frames.
mkdir -p "$work/shared"
cd "$work/shared"
SHARED=1 "$here/make_shot.sh" 6 > shot.rib
submit --chunk 2 --threads 1 --wait shot.rib > submit.out || { cat submit.out; fail "shared-cache shot failed"; }
grep -q "6/6 frames done.*shared cache merged" submit.out || { cat submit.out; fail "shared cache not merged"; }
grep -q "shared.icache: [0-9]* records from 3 files" shot.farm/logs/task.merge.0.log || fail "merge: $(cat shot.farm/logs/task.merge.0.log)"
records=$("$bin/icache" info shared.icache | sed -n 's/.*: \([0-9]*\) records$/\1/p')
[ "${records:-0}" -gt 100 ] || fail "the merged cache has ${records:-no} records"
for f in $(seq 6); do
    loaded=$(grep -o '"loaded_records": [0-9]*' "shot.farm/stats/frame.$f.json" | grep -o '[0-9]*$')
    [ "${loaded:-0}" = "$records" ] || fail "frame $f loaded ${loaded:-no} of the merged cache's $records records"
done
echo "5: a shared cache: 3 cache tasks merged into $records records, read by every frame"
# 6. A shadow pass, a MakeShadow between frames, a frame that reads the map: the frames
# render in order in one process (one per frame would run MakeShadow before its pass).
mkdir -p "$work/passes/one"
cd "$work/passes"
cat > shot.rib <<'RIB'
Format 48 48 1
PixelSamples 2 2
Projection "perspective" "fov" [50]
FrameBegin 1
Display "map.z" "zfile" "z"
Translate 0 0 4
WorldBegin
Translate 0 0 0.5
Sphere 0.6 -0.6 0.6 360
Polygon "P" [-2 -2 1.5  2 -2 1.5  2 2 1.5  -2 2 1.5]
WorldEnd
FrameEnd
MakeShadow "map.z" "map.shad"
FrameBegin 2
Display "beauty.exr" "openexr" "rgba"
Translate 0.3 0 4
WorldBegin
LightSource "shadowspot" 1 "from" [0 0 -4] "to" [0 0 0] "coneangle" [0.8] "intensity" [20] "shadowname" ["map.shad"]
Surface "matte"
Translate 0 0 0.5
Sphere 0.6 -0.6 0.6 360
Polygon "P" [-2 -2 1.5  2 -2 1.5  2 2 1.5  -2 2 1.5]
WorldEnd
FrameEnd
RIB
(cd one && "$bin/reyes" ../shot.rib) || fail "the single-process shadow shot failed"
submit --chunk 1 --wait shot.rib > submit.out 2> submit.err || { cat submit.out submit.err; fail "the shadow shot failed"; }
grep -q "render in order in one task" submit.err || fail "no warning that the frames depend on each other: $(cat submit.err)"
grep -q "2/2 frames done" submit.out || { cat submit.out; fail "the shadow shot is not done"; }
"$bin/exrdiff" --exact beauty.exr one/beauty.exr > /dev/null || fail "the beauty pass differs from the single process's"
echo "6: a shadow pass and its MakeShadow: in order in one task, the beauty identical"
echo "farm test ($engine): all passed"
