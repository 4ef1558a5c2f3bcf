// The Slurm engine: a job of the graph is one sbatch script (a job array when it has several
// tasks), later jobs depend on earlier ones with afterok; states come from scontrol (sacct
// needs an accounting database many small clusters do not run), cancel is scancel.
#include <sstream>

#include "apps/farm/engine.h"

namespace farm {

namespace {

// "0-3,7" for sbatch --array.
std::string arrayList(const std::vector<int>& indices) {
    std::string s;
    for (size_t i = 0; i < indices.size();) {
        size_t j = i;
        while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
        if (!s.empty()) s.push_back(',');
        s.append(std::to_string(indices[i]));
        if (j > i) {
            s.push_back('-');
            s.append(std::to_string(indices[j]));
        }
        i = j + 1;
    }
    return s;
}

TaskState slurmState(const std::string& s) {
    if (s == "PENDING" || s == "CONFIGURING" || s == "REQUEUE_HOLD" || s == "REQUEUE_FED")
        return TaskState::Pending;
    if (s == "RUNNING" || s == "COMPLETING" || s == "SUSPENDED" || s == "REQUEUED" ||
        s == "STAGE_OUT" || s == "SIGNALING" || s == "RESIZING")
        return TaskState::Running;
    if (s == "COMPLETED") return TaskState::Succeeded;
    if (s == "CANCELLED" || s == "PREEMPTED" || s == "REVOKED") return TaskState::Cancelled;
    if (s == "FAILED" || s == "TIMEOUT" || s == "NODE_FAIL" || s == "OUT_OF_MEMORY" ||
        s == "BOOT_FAIL" || s == "DEADLINE")
        return TaskState::Failed;
    return TaskState::Unknown;
}

// key=value fields of one `scontrol -o show job` line.
std::map<std::string, std::string> fields(const std::string& line) {
    std::map<std::string, std::string> f;
    std::istringstream in(line);
    std::string word;
    while (in >> word) {
        const size_t eq = word.find('=');
        if (eq != std::string::npos) f[word.substr(0, eq)] = word.substr(eq + 1);
    }
    return f;
}

// "3", "3-5", "3-9:2", "1,4-5" (an array's pending rest) into indices.
std::vector<int> indicesOf(std::string text) {
    std::vector<int> out;
    const size_t pct = text.find('%');
    if (pct != std::string::npos) text = text.substr(0, pct);
    std::istringstream in(text);
    std::string part;
    while (std::getline(in, part, ',')) {
        int a = 0, b = 0, step = 1;
        if (std::sscanf(part.c_str(), "%d-%d:%d", &a, &b, &step) >= 2) {
            for (int i = a; i <= b; i += std::max(1, step)) out.push_back(i);
        } else if (std::sscanf(part.c_str(), "%d", &a) == 1) {
            out.push_back(a);
        }
    }
    return out;
}

class SlurmEngine final : public Engine {
  public:
    std::string name() const override { return "slurm"; }

    std::string script(const JobSpec& job, const std::string& jobDir,
                       const std::string& tag) const {
        const Resources& r = job.resources;
        const bool array = job.taskIndices.size() != 1 || job.taskIndices[0] != 0;
        std::ostringstream s;
        s << "#!/bin/sh\n";
        s << "#SBATCH --job-name=" << shellQuote("reyes:" + tag + ":" + job.name) << "\n";
        const std::string log = substituteTask(job.logPattern, array ? "%a" : "0");
        s << "#SBATCH --output=" << shellQuote(log) << "\n";
        s << "#SBATCH --chdir=" << shellQuote(job.workingDirectory) << "\n";
        if (array) s << "#SBATCH --array=" << arrayList(job.taskIndices) << "\n";
        if (r.threads > 0) s << "#SBATCH --cpus-per-task=" << r.threads << "\n";
        if (!r.memory.empty()) s << "#SBATCH --mem=" << shellQuote(r.memory) << "\n";
        if (!r.timeLimit.empty()) s << "#SBATCH --time=" << shellQuote(r.timeLimit) << "\n";
        if (!r.partition.empty()) s << "#SBATCH --partition=" << shellQuote(r.partition) << "\n";
        s << "#SBATCH " << (r.requeue ? "--requeue" : "--no-requeue") << "\n";
        for (const std::string& a : r.extraArgs) s << "#SBATCH " << a << "\n";
        s << "exec";
        for (const std::string& a : job.command) {
            if (a == "{TASK}") {
                s << (array ? " \"${SLURM_ARRAY_TASK_ID}\"" : " 0");
            } else {
                s << " " << shellQuote(a);
            }
        }
        s << "\n";
        (void)jobDir;
        return s.str();
    }

    std::string describe(const std::vector<JobSpec>& graph,
                         const std::string& jobDir) const override {
        std::ostringstream s;
        for (size_t j = 0; j < graph.size(); ++j) {
            s << "# job " << j << ": " << graph[j].name << " (sbatch --parsable";
            if (!graph[j].after.empty()) s << " --dependency=afterok:<job ids of";
            for (size_t a : graph[j].after) s << " " << graph[a].name;
            if (!graph[j].after.empty()) s << "> --kill-on-invalid-dep=yes";
            s << ")\n" << script(graph[j], jobDir, "dry-run");
        }
        return s.str();
    }

    bool submit(const std::vector<JobSpec>& graph, const std::string& jobDir, std::string& handle,
                std::string& error) override {
        std::vector<std::string> ids;
        const std::string tag = jobDir.substr(jobDir.find_last_of('/') + 1);
        for (size_t j = 0; j < graph.size(); ++j) {
            const std::string path =
                jobDir + "/scripts/" + graph[j].name + "." + std::to_string(time(nullptr)) + ".sh";
            if (!writeFileAtomically(path, script(graph[j], jobDir, tag))) {
                error = "cannot write " + path;
                return rollback(ids, error);
            }
            std::vector<std::string> argv = {"sbatch", "--parsable"};
            if (!graph[j].after.empty()) {
                std::string dep = "--dependency=afterok";
                for (size_t a : graph[j].after) dep += ":" + ids.at(a);
                argv.push_back(dep);
                argv.push_back("--kill-on-invalid-dep=yes");
            }
            argv.push_back(path);
            std::string out;
            const int rc = runCapture(argv, out, true);
            std::string id = out.substr(0, out.find_first_of(";\n"));
            if (rc != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
                error = "sbatch failed (exit " + std::to_string(rc) + "): " + out;
                return rollback(ids, error);
            }
            ids.push_back(id);
        }
        handle.clear();
        for (size_t j = 0; j < graph.size(); ++j)
            handle += (j ? " " : "") + graph[j].name + "=" + ids[j];
        return true;
    }

    std::map<TaskKey, TaskState> query(const std::string& handle, const std::string&) override {
        std::map<TaskKey, TaskState> states;
        std::istringstream in(handle);
        std::string pair;
        while (in >> pair) {
            const size_t eq = pair.find('=');
            if (eq == std::string::npos) continue;
            const std::string job = pair.substr(0, eq), id = pair.substr(eq + 1);
            std::string out;
            if (runCapture({"scontrol", "-o", "show", "job", id}, out, true) != 0)
                continue;  // forgotten
            std::istringstream lines(out);
            std::string line;
            while (std::getline(lines, line)) {
                auto f = fields(line);
                if (!f.count("JobState")) continue;
                const TaskState st = slurmState(f["JobState"]);
                if (f.count("ArrayTaskId"))
                    for (int i : indicesOf(f["ArrayTaskId"])) states[{job, i}] = st;
                else
                    states[{job, 0}] = st;
            }
        }
        return states;
    }

    bool cancel(const std::string& handle, const std::string&, std::string& error) override {
        std::vector<std::string> argv = {"scancel"};
        std::istringstream in(handle);
        std::string pair;
        while (in >> pair)
            if (pair.find('=') != std::string::npos)
                argv.push_back(pair.substr(pair.find('=') + 1));
        if (argv.size() == 1) return true;
        std::string out;
        if (runCapture(argv, out, true) != 0) {
            error = "scancel failed: " + out;
            return false;
        }
        return true;
    }

  private:
    static bool rollback(const std::vector<std::string>& ids, std::string&) {
        if (!ids.empty()) {
            std::vector<std::string> argv = {"scancel"};
            argv.insert(argv.end(), ids.begin(), ids.end());
            std::string out;
            runCapture(argv, out, true);
        }
        return false;
    }
};

}  // namespace

std::unique_ptr<Engine> makeSlurmEngine() {
    return std::make_unique<SlurmEngine>();
}

}  // namespace farm
