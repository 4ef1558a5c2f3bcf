#include "apps/farm/shot_job.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace farm {

namespace fs = std::filesystem;

namespace {

std::string absolute(const std::string& path, const std::string& base) {
    fs::path p(path);
    return (p.is_absolute() ? p : fs::path(base) / p).lexically_normal().string();
}

std::vector<std::string> splitTabs(const std::string& line) {
    std::vector<std::string> out;
    size_t start = 0;
    for (;;) {
        const size_t tab = line.find('\t', start);
        out.push_back(
            line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
        if (tab == std::string::npos) return out;
        start = tab + 1;
    }
}

std::map<std::string, std::vector<std::string>> readConf(const std::string& path) {
    std::map<std::string, std::vector<std::string>> conf;
    std::istringstream in(readFile(path));
    std::string line;
    while (std::getline(in, line)) {
        const size_t eq = line.find('=');
        if (eq != std::string::npos) conf[line.substr(0, eq)].push_back(line.substr(eq + 1));
    }
    return conf;
}

std::string hostName() {
    char h[256] = {};
    gethostname(h, sizeof h - 1);
    return h;
}

std::string statePath(const std::string& jobDir, const std::string& name) {
    return jobDir + "/state/" + name;
}

double now() {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
        .count();
}

// A frame's markers as its render starts: none of the last run's, "running" with where.
void startFrame(const std::string& jobDir, const std::string& n, const std::string& task) {
    fs::remove(statePath(jobDir, "frame." + n + ".failed"));
    fs::remove(statePath(jobDir, "frame." + n + ".done"));
    writeFileAtomically(
        statePath(jobDir, "frame." + n + ".running"),
        "host=" + hostName() + "\npid=" + std::to_string(getpid()) + "\ntask=" + task + "\n");
}

// ... and as it ends: "done" with each output's size when reyes exited 0 and every output is
// there, else "failed" with why. Returns why ("" when done).
std::string endFrame(const FramePlan& f, const std::string& jobDir, int rc, double seconds,
                     const std::string& log) {
    const std::string n = std::to_string(f.number);
    std::string done = "seconds=" + std::to_string(seconds) + "\n", missing;
    for (const std::string& o : f.outputs) {
        std::error_code ec;
        const auto size = fs::file_size(o, ec);
        if (ec) missing += " " + o;
        done += "output=" + std::to_string(size) + " " + o + "\n";
    }
    std::string why;
    if (rc == 0 && missing.empty()) {
        writeFileAtomically(statePath(jobDir, "frame." + n + ".done"), done);
    } else {
        why = rc != 0 ? "reyes exited with " + std::to_string(rc) : "no" + missing;
        writeFileAtomically(statePath(jobDir, "frame." + n + ".failed"),
                            "why=" + why + "\nlog=" + log + "\n");
    }
    fs::remove(statePath(jobDir, "frame." + n + ".running"));
    return why;
}

// A log's first line: what runs, where.
std::string commandLine(const std::string& what, const std::vector<std::string>& argv) {
    std::string line = "reyes-submit: ";
    line.append(what).append(" on ").append(hostName()).push_back(':');
    for (const std::string& a : argv) line.append(" ").append(shellQuote(a));
    line.push_back('\n');
    return line;
}

}  // namespace

int ShotStatus::count(FrameState s) const {
    int n = 0;
    for (const FrameStatus& f : frames) n += f.state == s;
    return n;
}

bool planFrames(ShotPlan& plan, const std::string& frameList, std::string& error) {
    std::vector<std::string> argv = {plan.reyes};
    argv.insert(argv.end(), plan.reyesArgs.begin(), plan.reyesArgs.end());
    if (!frameList.empty()) argv.insert(argv.end(), {"--frames", frameList});
    argv.insert(argv.end(), {"--list-frames", plan.rib});
    std::string out;
    const int rc = runCapture(argv, out);
    // (1: errors in the input, reported above; the frames with them will fail as tasks and
    // be reported there, the others render.)
    if (rc == 1 && out.find('\t') != std::string::npos)
        std::fprintf(
            stderr,
            "reyes-submit: warning: the shot has errors (above); frames with them will fail\n");
    else if (rc != 0) {
        error = "reading the shot's frames failed (" + plan.reyes + " --list-frames " + plan.rib +
                ": exit " + std::to_string(rc) + ")";
        return false;
    }
    plan.frames.clear();
    plan.temporal = false;
    plan.passes = false;
    std::string ribShotFile;
    std::istringstream in(out);
    std::string line;
    while (std::getline(in, line)) {
        if (line == "#makes\t1") plan.passes = true;  // textures made from frames' pictures
        if (line.empty() || line[0] == '#') continue;
        const auto cols = splitTabs(line);
        if (cols.size() < 6) continue;
        FramePlan f;
        f.number = std::atoi(cols[0].c_str());
        f.temporal = cols[1] == "1";
        if (f.temporal && cols[2] != "-") ribShotFile = absolute(cols[2], plan.workingDirectory);
        if (cols[3] != "-")
            f.cacheFile = absolute(cols[3], plan.workingDirectory), f.cacheMode = cols[4];
        plan.passes = plan.passes || cols[5] == "1";
        for (size_t k = 6; k < cols.size(); ++k)
            f.outputs.push_back(absolute(cols[k], plan.workingDirectory));
        plan.temporal = plan.temporal || f.temporal;
        plan.frames.push_back(f);
    }
    if (plan.frames.empty()) {
        error = "the shot " + plan.rib + " has no frames to render";
        return false;
    }
    if (plan.shotCache.empty()) plan.shotCache = ribShotFile;
    // Frames that write depth or shadow maps feed the frames after them (a shadow pass, then
    // the beauty): the shot renders in order, in one task.
    if (plan.passes && plan.chunk < int(plan.frames.size())) {
        std::fprintf(
            stderr,
            "reyes-submit: warning: frames of %s write depth or shadow maps, or textures are "
            "made from them, that later frames read; its %zu frames render in order in one "
            "task\n",
            plan.rib.c_str(), plan.frames.size());
        plan.chunk = int(plan.frames.size());
    }
    // A shared cache: every frame reads and names the same file, none caches temporally.
    plan.sharedCache.clear();
    bool shared = !plan.temporal && plan.frames.size() > 1;
    for (const FramePlan& f : plan.frames)
        shared = shared && !f.cacheFile.empty() && f.cacheFile == plan.frames[0].cacheFile &&
                 f.cacheMode.find('r') != std::string::npos;
    if (shared) plan.sharedCache = plan.frames[0].cacheFile;
    return true;
}

bool savePlan(const ShotPlan& plan, const std::string& jobDir, std::string& error) {
    std::ostringstream c;
    c << "version=1\nrib=" << plan.rib << "\ncwd=" << plan.workingDirectory
      << "\nreyes=" << plan.reyes << "\nsubmit=" << plan.submit << "\nengine=" << plan.engine
      << "\nchunk=" << plan.chunk << "\nslots=" << plan.slots
      << "\ntemporal=" << (plan.temporal ? 1 : 0) << "\nshotcache=" << plan.shotCache
      << "\nsharedcache=" << plan.sharedCache << "\npasses=" << (plan.passes ? 1 : 0)
      << "\nthreads=" << plan.resources.threads << "\nmemory=" << plan.resources.memory
      << "\ntime=" << plan.resources.timeLimit << "\npartition=" << plan.resources.partition
      << "\nrequeue=" << (plan.resources.requeue ? 1 : 0) << "\n";
    for (const std::string& a : plan.reyesArgs) c << "reyesarg=" << a << "\n";
    for (const std::string& a : plan.resources.extraArgs) c << "engarg=" << a << "\n";
    std::ostringstream f;
    for (const FramePlan& fr : plan.frames) {
        f << fr.number << "\t" << (fr.temporal ? 1 : 0);
        for (const std::string& o : fr.outputs) f << "\t" << o;
        f << "\n";
    }
    if (!writeFileAtomically(jobDir + "/job.conf", c.str()) ||
        !writeFileAtomically(jobDir + "/frames.tsv", f.str())) {
        error = "cannot write the plan in " + jobDir;
        return false;
    }
    return true;
}

bool loadPlan(ShotPlan& plan, const std::string& jobDir, std::string& error) {
    if (!fs::exists(jobDir + "/job.conf")) {
        error = jobDir + " is not a reyes-submit job folder (no job.conf)";
        return false;
    }
    auto conf = readConf(jobDir + "/job.conf");
    auto one = [&](const char* k) { return conf[k].empty() ? std::string() : conf[k][0]; };
    if (one("version") != "1") {
        error = jobDir + "/job.conf: unknown version '" + one("version") + "'";
        return false;
    }
    plan.rib = one("rib");
    plan.workingDirectory = one("cwd");
    plan.reyes = one("reyes");
    plan.submit = one("submit");
    plan.engine = one("engine");
    if (!makeEngine(plan.engine, 1)) {
        error = jobDir + "/job.conf: unknown engine '" + plan.engine + "'";
        return false;
    }
    plan.chunk = std::max(1, std::atoi(one("chunk").c_str()));
    plan.slots = std::max(1, std::atoi(one("slots").c_str()));
    plan.temporal = one("temporal") == "1";
    plan.shotCache = one("shotcache");
    plan.sharedCache = one("sharedcache");
    plan.passes = one("passes") == "1";
    plan.resources.threads = std::atoi(one("threads").c_str());
    plan.resources.memory = one("memory");
    plan.resources.timeLimit = one("time");
    plan.resources.partition = one("partition");
    plan.resources.requeue = one("requeue") == "1";
    plan.reyesArgs = conf["reyesarg"];
    plan.resources.extraArgs = conf["engarg"];
    plan.frames.clear();
    std::istringstream in(readFile(jobDir + "/frames.tsv"));
    std::string line;
    while (std::getline(in, line)) {
        const auto cols = splitTabs(line);
        if (cols.size() < 2) continue;
        FramePlan f;
        f.number = std::atoi(cols[0].c_str());
        f.temporal = cols[1] == "1";
        f.outputs.assign(cols.begin() + 2, cols.end());
        plan.frames.push_back(f);
    }
    if (plan.frames.empty()) {
        error = jobDir + "/frames.tsv: no frames";
        return false;
    }
    return true;
}

std::vector<JobSpec> shotGraph(const ShotPlan& plan, const std::string& jobDir, bool withRecordPass,
                               const std::vector<int>& cacheChunks, const std::vector<int>& chunks,
                               bool force) {
    std::vector<JobSpec> graph;
    auto job = [&](const std::string& name, std::vector<int> tasks) {
        JobSpec j;
        j.name = name;
        j.taskIndices = std::move(tasks);
        j.command = {plan.submit, "--run-task", jobDir, name, "{TASK}"};
        if (force) j.command.push_back("--force");
        j.workingDirectory = plan.workingDirectory;
        j.logPattern = jobDir + "/logs/task." + name + ".{TASK}.log";
        j.resources = plan.resources;
        return j;
    };
    if (withRecordPass && plan.temporal) graph.push_back(job("icache", {0}));
    if (withRecordPass && !plan.sharedCache.empty()) {
        if (!cacheChunks.empty()) graph.push_back(job("cache", cacheChunks));
        JobSpec merge = job("merge", {0});
        if (!cacheChunks.empty()) merge.after = {0};
        graph.push_back(merge);
    }
    if (!chunks.empty()) {
        JobSpec frames = job("frames", chunks);
        if (!graph.empty()) frames.after = {graph.size() - 1};
        graph.push_back(frames);
    }
    return graph;
}

std::vector<int> missingCacheChunks(const ShotPlan& plan, const std::string& jobDir, bool force) {
    std::vector<int> out;
    for (int c = 0; c < plan.chunks(); ++c) {
        const std::string file = jobDir + "/cache/chunk." + std::to_string(c) + ".icache";
        if (force || !fs::exists(statePath(jobDir, "cache." + std::to_string(c) + ".done")) ||
            !fs::exists(file))
            out.push_back(c);
    }
    return out;
}

bool recordPassDone(const ShotPlan& plan, const std::string& jobDir) {
    if (!plan.sharedCache.empty()) {
        const std::string marker = readFile(statePath(jobDir, "merge.done"));
        if (marker.find("merged=0\n") != std::string::npos) return true;  // worlds differ: none
        std::error_code ec;
        const auto size = fs::file_size(plan.sharedCache, ec);
        return !ec && marker.find("size=" + std::to_string(size) + "\n") != std::string::npos;
    }
    if (!plan.temporal) return true;
    std::error_code ec;
    const std::string marker = readFile(statePath(jobDir, "icache.done"));
    if (marker.empty() || !fs::exists(plan.shotCache)) return false;
    // The cache the marker recorded, not one left over from another run.
    return marker.find("size=" + std::to_string(fs::file_size(plan.shotCache, ec)) + "\n") !=
           std::string::npos;
}

bool frameDone(const FramePlan& f, const std::string& jobDir) {
    const std::string marker =
        readFile(statePath(jobDir, "frame." + std::to_string(f.number) + ".done"));
    if (marker.empty()) return false;
    for (const std::string& o : f.outputs) {
        std::error_code ec;
        const auto size = fs::file_size(o, ec);
        if (ec) return false;
        if (marker.find("output=" + std::to_string(size) + " " + o + "\n") == std::string::npos)
            return false;
    }
    return true;
}

int runTask(const std::string& jobDir, const std::string& job, int index, bool force) {
    ShotPlan plan;
    std::string error;
    if (!loadPlan(plan, jobDir, error)) {
        std::fprintf(stderr, "reyes-submit: %s\n", error.c_str());
        return 2;
    }
    fs::create_directories(jobDir + "/state");
    fs::create_directories(jobDir + "/logs");
    fs::create_directories(jobDir + "/stats");
    std::vector<std::string> base = {plan.reyes};
    base.insert(base.end(), plan.reyesArgs.begin(), plan.reyesArgs.end());
    if (plan.temporal) base.insert(base.end(), {"--shot-cache", plan.shotCache});
    // The frames read the merged cache; no frame writes it.
    const bool readShared = !plan.sharedCache.empty() && job == "frames";
    if (readShared) base.insert(base.end(), {"--icache-mode", "r"});
    if (job == "icache") {
        if (!force && recordPassDone(plan, jobDir)) {
            std::printf("reyes-submit: the shot's record pass is done already (%s)\n",
                        plan.shotCache.c_str());
            return 0;
        }
        fs::remove(statePath(jobDir, "icache.failed"));
        std::vector<std::string> argv = base;
        argv.insert(argv.end(),
                    {"--icache-pass", "--stats", jobDir + "/stats/icache.json", plan.rib});
        const double start = now();
        const int rc = runLogged(argv, plan.workingDirectory, jobDir + "/logs/icache.log");
        std::error_code ec;
        const auto size = fs::file_size(plan.shotCache, ec);
        if (rc == 0 && !ec) {
            writeFileAtomically(statePath(jobDir, "icache.done"),
                                "seconds=" + std::to_string(now() - start) +
                                    "\nsize=" + std::to_string(size) + "\n");
            std::printf("reyes-submit: record pass done in %.1f s\n", now() - start);
            return 0;
        }
        writeFileAtomically(
            statePath(jobDir, "icache.failed"),
            "exit=" + std::to_string(rc) + "\nlog=" + jobDir + "/logs/icache.log\n");
        std::printf("reyes-submit: record pass failed (exit %d): see %s/logs/icache.log\n", rc,
                    jobDir.c_str());
        return 1;
    }
    if (job == "cache" && index >= 0 && index < plan.chunks()) {
        // A chunk's records, in a file of its own, started empty: the frames of the chunk in
        // order, each reading what the ones before it made (as one process would).
        const std::string k = std::to_string(index);
        const std::string file = jobDir + "/cache/chunk." + k + ".icache";
        if (!force && fs::exists(statePath(jobDir, "cache." + k + ".done")) && fs::exists(file)) {
            std::printf("reyes-submit: cache task %s is done already\n", k.c_str());
            return 0;
        }
        fs::create_directories(jobDir + "/cache");
        fs::remove(file);
        std::string list;
        for (int f = index * plan.chunk;
             f < std::min(int(plan.frames.size()), (index + 1) * plan.chunk); ++f)
            list += (list.empty() ? "" : ",") + std::to_string(plan.frames[size_t(f)].number);
        std::vector<std::string> argv = base;
        argv.insert(argv.end(),
                    {"--records-only", "--frames", list, "--icache-file", file, "--icache-mode",
                     "rw", "--stats", jobDir + "/stats/cache." + k + ".json", plan.rib});
        const std::string log = jobDir + "/logs/cache." + k + ".log";
        writeFileAtomically(log, commandLine("cache task " + k, argv));
        const int rc = runLogged(argv, plan.workingDirectory, log);
        if (rc != 0 || !fs::exists(file)) {
            std::printf("reyes-submit: cache task %s failed (exit %d): see %s\n", k.c_str(), rc,
                        log.c_str());
            return 1;
        }
        writeFileAtomically(statePath(jobDir, "cache." + k + ".done"), "frames=" + list + "\n");
        return 0;
    }
    if (job == "merge") {
        std::vector<std::string> argv = {(fs::path(plan.submit).parent_path() / "icache").string(),
                                         "merge", plan.sharedCache};
        for (int c = 0; c < plan.chunks(); ++c) {
            const std::string file = jobDir + "/cache/chunk." + std::to_string(c) + ".icache";
            if (fs::exists(file)) argv.push_back(file);
        }
        std::string out;
        const int rc = runCapture(argv, out, true);
        std::fputs(out.c_str(), stdout);
        if (rc != 0 && out.find("another world") != std::string::npos) {
            // Frames of different worlds share no records (a single process would refuse the
            // file too): each frame makes its own.
            std::printf("reyes-submit: the frames' worlds differ: no shared cache\n");
            writeFileAtomically(statePath(jobDir, "merge.done"), "merged=0\n");
            return 0;
        }
        std::error_code ec;
        const auto size = fs::file_size(plan.sharedCache, ec);
        if (rc != 0 || ec) {
            std::printf("reyes-submit: merging the cache files failed (exit %d)\n", rc);
            return 1;
        }
        writeFileAtomically(statePath(jobDir, "merge.done"),
                            "merged=1\nsize=" + std::to_string(size) + "\n");
        return 0;
    }
    if (job != "frames" || index < 0 || index >= plan.chunks()) {
        std::fprintf(stderr, "reyes-submit: no task %s %d in %s\n", job.c_str(), index,
                     jobDir.c_str());
        return 2;
    }
    const int first = index * plan.chunk,
              last = std::min(int(plan.frames.size()), (index + 1) * plan.chunk);
    if (plan.passes) {
        // Frames that feed each other (depth and shadow passes, textures made between
        // frames): one process renders the chunk in order, as `reyes shot.rib` would; a
        // request between frames (MakeShadow of a later pass) must not run in a process
        // that skips the frame it reads.
        bool allDone = !force;
        std::string list;
        for (int k = first; k < last; ++k) {
            allDone = allDone && frameDone(plan.frames[size_t(k)], jobDir);
            list += (list.empty() ? "" : ",") + std::to_string(plan.frames[size_t(k)].number);
        }
        if (allDone) {
            std::printf("reyes-submit: frames %s are done already; skipped\n", list.c_str());
            return 0;
        }
        const std::string k = std::to_string(index);
        const std::string log = jobDir + "/logs/frames." + k + ".log";
        std::vector<std::string> argv = base;
        argv.insert(argv.end(), {"--frames", list, "--stats",
                                 jobDir + "/stats/frames." + k + ".json", plan.rib});
        writeFileAtomically(log, commandLine("frames " + list, argv));
        for (int f = first; f < last; ++f) {
            const std::string n = std::to_string(plan.frames[size_t(f)].number);
            startFrame(jobDir, n, "frames." + k);
            writeFileAtomically(jobDir + "/logs/frame." + n + ".log",
                                "reyes-submit: rendered with frames " + list +
                                    " in one process: see " + log + "\n");
        }
        const double start = now();
        const int rc = runLogged(argv, plan.workingDirectory, log);
        const double seconds = (now() - start) / double(std::max(1, last - first));
        int failed = 0;
        for (int f = first; f < last; ++f)
            failed += !endFrame(plan.frames[size_t(f)], jobDir, rc, seconds, log).empty();
        std::printf("reyes-submit: frames %s %s in %.2f s\n", list.c_str(),
                    failed ? "failed" : "done", seconds * double(last - first));
        return failed ? 1 : 0;
    }
    int failed = 0;
    for (int k = first; k < last; ++k) {
        const FramePlan& f = plan.frames[size_t(k)];
        const std::string n = std::to_string(f.number);
        if (!force && frameDone(f, jobDir)) {
            std::printf("reyes-submit: frame %s is done already; skipped\n", n.c_str());
            continue;
        }
        startFrame(jobDir, n, "frames." + std::to_string(index));
        std::vector<std::string> argv = base;
        argv.insert(argv.end(),
                    {"--frames", n, "--stats", jobDir + "/stats/frame." + n + ".json", plan.rib});
        const std::string log = jobDir + "/logs/frame." + n + ".log";
        writeFileAtomically(log, commandLine("frame " + n, argv));
        const double start = now();
        const int rc = runLogged(argv, plan.workingDirectory, log);
        const double seconds = now() - start;
        const std::string why = endFrame(f, jobDir, rc, seconds, log);
        if (why.empty()) {
            std::printf("reyes-submit: frame %s done in %.2f s\n", n.c_str(), seconds);
        } else {
            std::printf("reyes-submit: frame %s failed: %s (see %s)\n", n.c_str(), why.c_str(),
                        log.c_str());
            ++failed;
        }
    }
    return failed ? 1 : 0;
}

std::vector<std::pair<std::string, std::string>> submissions(const std::string& jobDir) {
    std::vector<std::pair<std::string, std::string>> out;
    std::istringstream in(readFile(jobDir + "/submissions"));
    std::string line;
    while (std::getline(in, line)) {
        const size_t tab = line.find('\t');
        if (tab != std::string::npos) out.emplace_back(line.substr(0, tab), line.substr(tab + 1));
    }
    return out;
}

bool addSubmission(const std::string& jobDir, const std::string& engine,
                   const std::string& handle) {
    return writeFileAtomically(jobDir + "/submissions",
                               readFile(jobDir + "/submissions") + engine + "\t" + handle + "\n");
}

ShotStatus shotStatus(const ShotPlan& plan, const std::string& jobDir, Engine& engine) {
    ShotStatus st;
    std::map<TaskKey, TaskState> tasks;  // the latest submission's word on each task
    for (const auto& [name, handle] : submissions(jobDir)) {
        if (name != engine.name()) continue;
        for (const auto& [key, state] : engine.query(handle, jobDir)) tasks[key] = state;
    }
    for (const auto& [key, state] : tasks)
        st.active = st.active || state == TaskState::Pending || state == TaskState::Running;
    auto taskState = [&](const std::string& job, int i) {
        auto it = tasks.find({job, i});
        return it == tasks.end() ? TaskState::Unknown : it->second;
    };
    if (!plan.sharedCache.empty()) {
        const TaskState m = taskState("merge", 0);
        int cached = 0;
        for (int c = 0; c < plan.chunks(); ++c)
            cached += fs::exists(statePath(jobDir, "cache." + std::to_string(c) + ".done"));
        st.recordPass = recordPassDone(plan, jobDir) ? "done (shared cache merged)"
                        : m == TaskState::Failed || m == TaskState::Cancelled
                            ? "failed (see logs/task.cache.* and task.merge.0.log)"
                            : std::to_string(cached) + "/" + std::to_string(plan.chunks()) +
                                  " cache tasks done";
    }
    if (plan.temporal) {
        const TaskState t = taskState("icache", 0);
        st.recordPass = recordPassDone(plan, jobDir)                     ? "done"
                        : t == TaskState::Running                        ? "running"
                        : fs::exists(statePath(jobDir, "icache.failed")) ? "failed"
                        : t == TaskState::Pending                        ? "pending"
                        : t == TaskState::Unknown                        ? "pending"
                                                                         : "failed";
    }
    for (size_t k = 0; k < plan.frames.size(); ++k) {
        const FramePlan& f = plan.frames[k];
        const std::string n = std::to_string(f.number);
        FrameStatus fs_;
        fs_.frame = f.number;
        const int chunk = int(k) / plan.chunk;
        const TaskState t = taskState("frames", chunk);
        const std::string running = readFile(statePath(jobDir, "frame." + n + ".running"));
        const std::string failed = readFile(statePath(jobDir, "frame." + n + ".failed"));
        if (frameDone(f, jobDir)) {
            fs_.state = FrameState::Done;
            const std::string m = readFile(statePath(jobDir, "frame." + n + ".done"));
            fs_.seconds = std::atof(m.c_str() + (m.rfind("seconds=", 0) == 0 ? 8 : 0));
        } else if (!running.empty()) {
            const size_t h = running.find("host=");
            const std::string host = running.substr(h + 5, running.find('\n', h) - h - 5);
            if (t == TaskState::Running) {
                fs_.state = FrameState::Running;
                fs_.detail = "on " + host;
            } else {
                fs_.state = FrameState::Failed;
                fs_.detail = "stopped while rendering on " + host +
                             " (cancelled, killed or its node failed)";
            }
        } else if (!failed.empty()) {
            fs_.state = FrameState::Failed;
            const size_t w = failed.find("why=");
            fs_.detail = failed.substr(w + 4, failed.find('\n', w) - w - 4) + ", see " + jobDir +
                         "/logs/frame." + n + ".log";
        } else if (fs::exists(statePath(jobDir, "frame." + n + ".done"))) {
            fs_.detail = "rendered, but its outputs are gone or changed since";
        } else if (t == TaskState::Failed || t == TaskState::Cancelled ||
                   t == TaskState::Succeeded) {
            fs_.state = FrameState::Failed;
            fs_.detail =
                std::string("not rendered: its task ") + toString(t) +
                (st.recordPass == "failed" ? " (the record pass failed, see logs/icache.log)" : "");
        }
        st.frames.push_back(fs_);
    }
    return st;
}

}  // namespace farm
