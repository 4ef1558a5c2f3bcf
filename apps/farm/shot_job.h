// A shot on the farm: its job folder, the task graph made from the RIB's frames, the task
// runner the engines start, and the frames' state read back from the folder and the engine.
//
// JOBDIR/
//   job.conf            the plan: the RIB, its working folder, the reyes command, the chunking
//   frames.tsv          `reyes --list-frames` of the shot: each frame and the files it writes
//   submissions         one line per submission: engine and its handle (job ids)
//   scripts/            what was submitted (sbatch scripts)
//   logs/frame.N.log    each frame's reyes output; logs/task.JOB.I.log the task's own
//   stats/frame.N.json  each frame's --stats
//   state/              frame.N.done (its outputs and their sizes), frame.N.failed,
//                       frame.N.running (host, pid, task); icache.done / icache.failed
//   shot.tcache         the shot cache (temporal caching), when the RIB names none
#pragma once

#include <map>
#include <string>
#include <vector>

#include "apps/farm/engine.h"

namespace farm {

struct FramePlan {
    int number = 0;
    bool temporal = false;
    std::string cacheFile, cacheMode;  ///< Option "icache" "file" (absolute) and "mode"; "" none
    std::vector<std::string> outputs;  ///< absolute paths
};

struct ShotPlan {
    std::string rib, workingDirectory;  ///< absolute
    std::string reyes, submit;          ///< the programs, absolute
    std::string engine = "local";
    int chunk = 1, slots = 1;
    bool temporal = false;  ///< some frame uses temporal caching: a record pass first
    std::string shotCache;  ///< absolute
    /// Without temporal caching, one cache file every frame reads (Option "icache" "file"
    /// the same for all, its mode with "r"): cache tasks per chunk make records into files
    /// of their own, a merge task makes it of them (icache merge), then the frames read it.
    std::string sharedCache;
    bool passes = false;  ///< some frame writes a depth or shadow map: the frames run in order
    std::vector<std::string> reyesArgs;  ///< handed to every render (--res, --threads)
    Resources resources;
    std::vector<FramePlan> frames;

    int chunks() const { return int((frames.size() + size_t(chunk) - 1) / size_t(chunk)); }
};

/// Reads the frames of `plan.rib` through `reyes --list-frames` (with the plan's reyes
/// arguments and `frameList`, a --frames list or empty), filling plan.frames/temporal.
bool planFrames(ShotPlan& plan, const std::string& frameList, std::string& error);
bool savePlan(const ShotPlan& plan, const std::string& jobDir, std::string& error);
bool loadPlan(ShotPlan& plan, const std::string& jobDir, std::string& error);

/// The graph of a submission: the record pass (when `withRecordPass`: temporal caching's,
/// or with a shared cache the cache tasks of `cacheChunks` and the merge), then the chunks
/// `chunks` of the frames after it. `force`: tasks render frames already done.
std::vector<JobSpec> shotGraph(const ShotPlan& plan, const std::string& jobDir, bool withRecordPass,
                               const std::vector<int>& cacheChunks, const std::vector<int>& chunks,
                               bool force);
/// Chunks whose cache task (shared cache) has not finished.
std::vector<int> missingCacheChunks(const ShotPlan& plan, const std::string& jobDir, bool force);

/// What an engine runs: task `index` of job `job` ("icache", "cache", "merge" or "frames").
/// Exit 0 when what it has to do is done.
int runTask(const std::string& jobDir, const std::string& job, int index, bool force);

enum class FrameState { Done, Running, Failed, Pending };
struct FrameStatus {
    int frame = 0;
    FrameState state = FrameState::Pending;
    double seconds = 0;  ///< a done frame's render time
    std::string detail;  ///< why it failed, where it runs
};
struct ShotStatus {
    std::vector<FrameStatus> frames;
    std::string recordPass;  ///< "", "done", "running", "pending", "failed" (with a shared cache,
                             ///< what its tasks did)
    bool active = false;     ///< the engine still has tasks pending or running
    int count(FrameState s) const;
};
ShotStatus shotStatus(const ShotPlan& plan, const std::string& jobDir, Engine& engine);

/// Whether frame `f`'s outputs are all there, as its done marker recorded them.
bool frameDone(const FramePlan& f, const std::string& jobDir);
/// The records the frames need are there: the shot cache (temporal caching) or the merged
/// shared cache, as their markers recorded them (true when the shot needs neither).
bool recordPassDone(const ShotPlan& plan, const std::string& jobDir);

/// The submissions' handles, oldest first (engine name, handle).
std::vector<std::pair<std::string, std::string>> submissions(const std::string& jobDir);
bool addSubmission(const std::string& jobDir, const std::string& engine, const std::string& handle);

}  // namespace farm
