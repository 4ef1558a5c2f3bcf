// The farm engine interface behind reyes-submit: submit a graph of jobs (each an array of
// tasks, each task one command line), ask for the state of their tasks, cancel them. Slurm
// is one implementation (slurm_engine.cpp) and a local process pool another
// (local_engine.cpp); an OpenCue, Tractor or Deadline back end is one more file of this shape
// (docs/farm.md). Engines know nothing of RIB, frames or images: shot_job.h does.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace farm {

/// What a task may ask of the machine that runs it.
struct Resources {
    int threads = 0;                     ///< cores per task (0: the engine's default)
    std::string memory;                  ///< e.g. "4G" (empty: the engine's default)
    std::string timeLimit;               ///< e.g. "02:00:00" (empty: the engine's default)
    std::string partition;               ///< a queue / partition name (empty: the default one)
    std::vector<std::string> extraArgs;  ///< handed to the engine as they are (sbatch's own)
    bool requeue = false;                ///< the engine may run a task again after a node failure
};

/// One job: an array of tasks with the same command line, `{TASK}` in it replaced by the
/// task's index. It starts when every job in `after` (earlier indices) has succeeded.
struct JobSpec {
    std::string name;                  ///< e.g. "icache", "frames"
    std::vector<size_t> after;         ///< jobs (indices into the graph) it waits for
    std::vector<int> taskIndices;      ///< the tasks to run (a resume runs some of them)
    std::vector<std::string> command;  ///< argv of a task
    std::string workingDirectory;
    std::string logPattern;  ///< the task's own log; `{TASK}` as in command
    Resources resources;
};

enum class TaskState { Pending, Running, Succeeded, Failed, Cancelled, Unknown };
const char* toString(TaskState s);

/// The engine's view of one task: job `name` (the JobSpec's), index `index`.
struct TaskKey {
    std::string job;
    int index = 0;
    bool operator<(const TaskKey& o) const {
        return std::tie(job, index) < std::tie(o.job, o.index);
    }
};

class Engine {
  public:
    virtual ~Engine() = default;
    virtual std::string name() const = 0;
    /// The text a user would see submitted (scripts, command lines): --dry-run prints it.
    virtual std::string describe(const std::vector<JobSpec>& graph,
                                 const std::string& jobDir) const = 0;
    /// Submits the graph; `handle` gets what query() and cancel() need later (kept in the job
    /// folder). False with `error` when the engine refused.
    virtual bool submit(const std::vector<JobSpec>& graph, const std::string& jobDir,
                        std::string& handle, std::string& error) = 0;
    /// The state of every task the engine still knows of (finished tasks may be forgotten:
    /// the job folder's own markers say how they ended).
    virtual std::map<TaskKey, TaskState> query(const std::string& handle,
                                               const std::string& jobDir) = 0;
    virtual bool cancel(const std::string& handle, const std::string& jobDir,
                        std::string& error) = 0;
};

/// "slurm" or "local" (`slots`: tasks at once for the local pool); null for another name.
std::unique_ptr<Engine> makeEngine(const std::string& name, int slots);

// Process helpers shared by the engines and the task runner.
/// Runs argv, its stdout into `out` (stderr too when `mergeStderr`); returns the exit status
/// (128 + signal if it died of one, 127 if it could not start).
int runCapture(const std::vector<std::string>& argv, std::string& out, bool mergeStderr = false);
/// Starts argv in `cwd` with stdout and stderr appended to `log`: its pid (-1: not started).
int spawnLogged(const std::vector<std::string>& argv, const std::string& cwd,
                const std::string& log);
/// The same, waited for; the status as runCapture's.
int runLogged(const std::vector<std::string>& argv, const std::string& cwd, const std::string& log);
/// argv with `{TASK}` replaced by `index`.
std::vector<std::string> substituteTask(const std::vector<std::string>& argv, int index);
/// `text` with `{TASK}` replaced by `task` (an index, or an engine's own placeholder).
std::string substituteTask(std::string text, const std::string& task);
/// Shell-quoted for a script or a printed command line.
std::string shellQuote(const std::string& s);
/// Writes `text` to `path` whole or not at all.
bool writeFileAtomically(const std::string& path, const std::string& text);
std::string readFile(const std::string& path);

}  // namespace farm
