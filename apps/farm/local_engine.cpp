// The local engine: the same graph on this machine, run by a detached runner process (its own
// session, so that cancel stops it and every task with one signal to its process group) with
// a pool of `slots` tasks at once. Its state lives in the job folder (local/): the runner's
// pid and a file per task, so --status and --wait work from any later command.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <thread>

#include "apps/farm/engine.h"

namespace farm {

namespace {

std::string taskFile(const std::string& jobDir, const std::string& run, const std::string& job,
                     int i) {
    return jobDir + "/local/" + run + "." + job + "." + std::to_string(i) + ".state";
}

bool alive(pid_t pid) {
    return pid > 0 && (kill(pid, 0) == 0 || errno == EPERM);
}

// The runner: jobs in order, each when the jobs it waits for succeeded, `slots` tasks at once.
void runGraph(const std::vector<JobSpec>& graph, const std::string& jobDir, const std::string& run,
              int slots) {
    std::vector<bool> succeeded(graph.size(), false);
    for (size_t j = 0; j < graph.size(); ++j) {
        const JobSpec& job = graph[j];
        bool ready = true;
        for (size_t a : job.after) ready = ready && succeeded[a];
        if (!ready) {
            for (int i : job.taskIndices)
                writeFileAtomically(taskFile(jobDir, run, job.name, i), "cancelled\n");
            continue;
        }
        std::map<pid_t, int> running;
        size_t next = 0;
        bool allOk = true;
        while (next < job.taskIndices.size() || !running.empty()) {
            while (next < job.taskIndices.size() && int(running.size()) < std::max(1, slots)) {
                const int i = job.taskIndices[next++];
                const std::string log = substituteTask(job.logPattern, std::to_string(i));
                writeFileAtomically(taskFile(jobDir, run, job.name, i), "running\n");
                const pid_t pid =
                    spawnLogged(substituteTask(job.command, i), job.workingDirectory, log);
                if (pid < 0) {
                    writeFileAtomically(taskFile(jobDir, run, job.name, i), "failed 127\n");
                    allOk = false;
                    continue;
                }
                running[pid] = i;
            }
            if (running.empty()) break;
            int status = 0;
            const pid_t done = waitpid(-1, &status, 0);
            if (done < 0) {
                if (errno == EINTR) continue;
                break;
            }
            auto it = running.find(done);
            if (it == running.end()) continue;
            const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
            writeFileAtomically(
                taskFile(jobDir, run, job.name, it->second),
                rc == 0 ? std::string("succeeded\n") : "failed " + std::to_string(rc) + "\n");
            allOk = allOk && rc == 0;
            running.erase(it);
        }
        succeeded[j] = allOk;
    }
}

class LocalEngine final : public Engine {
  public:
    explicit LocalEngine(int slots) : slots_(std::max(1, slots)) {}
    std::string name() const override { return "local"; }

    std::string describe(const std::vector<JobSpec>& graph, const std::string&) const override {
        std::ostringstream s;
        s << "# local engine: " << slots_ << " task(s) at once, jobs in this order\n";
        for (const JobSpec& job : graph) {
            s << "# job " << job.name;
            if (!job.after.empty()) s << " (after";
            for (size_t a : job.after) s << " " << graph[a].name;
            if (!job.after.empty()) s << " succeeds)";
            s << ", in " << job.workingDirectory << "\n";
            for (int i : job.taskIndices) {
                for (const std::string& a : substituteTask(job.command, i))
                    s << shellQuote(a) << " ";
                const std::string log = substituteTask(job.logPattern, std::to_string(i));
                s << ">> " << shellQuote(log) << " 2>&1\n";
            }
        }
        return s.str();
    }

    bool submit(const std::vector<JobSpec>& graph, const std::string& jobDir, std::string& handle,
                std::string& error) override {
        std::filesystem::create_directories(jobDir + "/local");
        // A run name unique in the folder: the count of earlier runs.
        int n = 0;
        while (std::filesystem::exists(jobDir + "/local/run" + std::to_string(n) + ".pid")) ++n;
        const std::string run = "run" + std::to_string(n);
        for (const JobSpec& job : graph)
            for (int i : job.taskIndices)
                writeFileAtomically(taskFile(jobDir, run, job.name, i), "pending\n");
        const std::string pidFile = jobDir + "/local/" + run + ".pid";
        int ready[2];
        if (pipe(ready) != 0) {
            error = "pipe failed";
            return false;
        }
        const pid_t child = fork();
        if (child < 0) {
            error = std::string("fork failed: ") + std::strerror(errno);
            return false;
        }
        if (child == 0) {
            // Detached: its own session (and process group), adopted by init when we return.
            close(ready[0]);
            if (fork() != 0) _exit(0);
            setsid();  // (the grandchild: it leads its new group, so -pid reaches it all)
            signal(SIGPIPE, SIG_DFL);
            const int null = open("/dev/null", O_RDWR);
            if (null >= 0) {
                dup2(null, 0);
                dup2(null, 1);
                dup2(null, 2);
                close(null);
            }
            writeFileAtomically(pidFile, std::to_string(getpid()) + "\n");
            const char ok = 1;
            if (write(ready[1], &ok, 1) != 1) _exit(1);
            close(ready[1]);
            runGraph(graph, jobDir, run, slots_);
            writeFileAtomically(jobDir + "/local/" + run + ".finished", "finished\n");
            _exit(0);
        }
        close(ready[1]);
        int status = 0;
        waitpid(child, &status, 0);
        char ok = 0;
        const bool started = read(ready[0], &ok, 1) == 1 && ok == 1;
        close(ready[0]);
        if (!started) {
            error = "the local runner did not start";
            return false;
        }
        handle = run;
        return true;
    }

    std::map<TaskKey, TaskState> query(const std::string& handle,
                                       const std::string& jobDir) override {
        std::map<TaskKey, TaskState> states;
        const std::string prefix = handle + ".";
        const pid_t pid = pid_t(std::atol(readFile(jobDir + "/local/" + handle + ".pid").c_str()));
        const bool runnerAlive =
            alive(pid) && !std::filesystem::exists(jobDir + "/local/" + handle + ".finished");
        std::error_code ec;
        for (const auto& e : std::filesystem::directory_iterator(jobDir + "/local", ec)) {
            const std::string name = e.path().filename().string();
            if (name.rfind(prefix, 0) != 0 || name.size() < 6 ||
                name.substr(name.size() - 6) != ".state")
                continue;
            const std::string mid = name.substr(prefix.size(), name.size() - prefix.size() - 6);
            const size_t dot = mid.find_last_of('.');
            if (dot == std::string::npos) continue;
            const TaskKey key{mid.substr(0, dot), std::atoi(mid.c_str() + dot + 1)};
            const std::string s = readFile(e.path().string());
            TaskState st = TaskState::Unknown;
            if (s.rfind("pending", 0) == 0)
                st = TaskState::Pending;
            else if (s.rfind("running", 0) == 0)
                st = TaskState::Running;
            else if (s.rfind("succeeded", 0) == 0)
                st = TaskState::Succeeded;
            else if (s.rfind("failed", 0) == 0)
                st = TaskState::Failed;
            else if (s.rfind("cancelled", 0) == 0)
                st = TaskState::Cancelled;
            // A runner that is gone left these as they were: they will not run now.
            if (!runnerAlive && (st == TaskState::Pending || st == TaskState::Running))
                st = TaskState::Cancelled;
            states[key] = st;
        }
        return states;
    }

    bool cancel(const std::string& handle, const std::string& jobDir, std::string& error) override {
        const pid_t pid = pid_t(std::atol(readFile(jobDir + "/local/" + handle + ".pid").c_str()));
        if (!alive(pid)) return true;
        // The runner leads its process group: the signal reaches every task and render.
        if (kill(-pid, SIGTERM) != 0 && errno != ESRCH) {
            error = std::string("cannot signal the local runner: ") + std::strerror(errno);
            return false;
        }
        for (int k = 0; k < 100 && alive(pid); ++k)
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        return true;
    }

  private:
    int slots_;
};

}  // namespace

std::unique_ptr<Engine> makeSlurmEngine();

std::unique_ptr<Engine> makeEngine(const std::string& name, int slots) {
    if (name == "slurm") return makeSlurmEngine();
    if (name == "local") return std::make_unique<LocalEngine>(slots);
    return nullptr;
}

}  // namespace farm
