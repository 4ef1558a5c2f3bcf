// reyes-submit: a RIB shot to a render farm as a graph of tasks (the shot's irradiance record
// pass, then its frames in chunks, as a job array that depends on it), on an existing farm
// manager (Slurm) or on this machine's process pool. docs/farm.md.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "apps/farm/shot_job.h"

namespace fs = std::filesystem;
using namespace farm;

namespace {

const char* kUsage =
    "usage: reyes-submit [options] shot.rib         submit a shot\n"
    "       reyes-submit --status JOBDIR [--wait]    frames done / running / failed / pending\n"
    "       reyes-submit --resume JOBDIR [--wait]    submit again what is missing or failed\n"
    "       reyes-submit --cancel JOBDIR             stop every task of the shot\n"
    "options:\n"
    "  --engine slurm|local  where tasks run (default local: a process pool on this machine)\n"
    "  --chunk N             frames per task (default 1)\n"
    "  --wait                block until the shot is done; exit 1 if a frame failed\n"
    "  --jobdir DIR          the job folder (default NAME.farm beside the shot's working folder)\n"
    "  --frames LIST         only these frames (A-B, A, A- or a comma list)\n"
    "  --threads N           cores per task (reyes --threads N; sbatch --cpus-per-task N)\n"
    "  --slots N             local engine: tasks at once (default: cores / threads)\n"
    "  --partition P  --time T  --mem M   Slurm's partition, time limit and memory per task\n"
    "  --sbatch-arg ARG      one more #SBATCH line (repeatable)\n"
    "  --requeue             let the engine run a task again after a node failure\n"
    "  --force               render frames whose outputs exist already\n"
    "  --res W H             reyes --res W H for every frame\n"
    "  --reyes PATH          the reyes program (default: the one beside reyes-submit)\n"
    "  --shot-cache FILE     the shot cache file (temporal caching; default JOBDIR/shot.tcache)\n"
    "  --dry-run             print what would be submitted, submit nothing\n";

struct Args {
    std::string engine = "local", jobDir, rib, frames, reyes, shotCache, status, resume, cancel;
    int chunk = 1, threads = 0, slots = 0, xres = 0, yres = 0;
    std::string partition, timeLimit, memory;
    std::vector<std::string> sbatchArgs;
    bool wait = false, dryRun = false, force = false, requeue = false;
    // --run-task JOBDIR JOB INDEX (what the engines start)
    bool runTask = false;
    std::string taskDir, taskJob;
    int taskIndex = 0;
};

std::string selfPath() {
    std::error_code ec;
    const auto p = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string("reyes-submit") : p.string();
}

bool parseArgs(int argc, char** argv, Args& a, std::string& error) {
    auto need = [&](int i, int n) {
        if (i + n < argc) return true;
        error = std::string(argv[i]) + " needs " + std::to_string(n) + " value(s)";
        return false;
    };
    auto number = [&](const char* s, int& out, int min) {
        char* end = nullptr;
        const long v = std::strtol(s, &end, 10);
        if (!*s || *end || v < min || v > 1000000) {
            error =
                std::string("not a number of at least ") + std::to_string(min) + ": '" + s + "'";
            return false;
        }
        out = int(v);
        return true;
    };
    for (int i = 1; i < argc; ++i) {
        const std::string o = argv[i];
        if (o == "--engine") {
            if (!need(i, 1)) return false;
            a.engine = argv[++i];
            if (a.engine != "slurm" && a.engine != "local") {
                error = "--engine takes slurm or local, not '" + a.engine + "'";
                return false;
            }
        } else if (o == "--chunk") {
            if (!need(i, 1) || !number(argv[++i], a.chunk, 1)) return false;
        } else if (o == "--threads") {
            if (!need(i, 1) || !number(argv[++i], a.threads, 1)) return false;
        } else if (o == "--slots") {
            if (!need(i, 1) || !number(argv[++i], a.slots, 1)) return false;
        } else if (o == "--res") {
            if (!need(i, 2) || !number(argv[i + 1], a.xres, 1) || !number(argv[i + 2], a.yres, 1))
                return false;
            i += 2;
        } else if (o == "--wait") {
            a.wait = true;
        } else if (o == "--dry-run") {
            a.dryRun = true;
        } else if (o == "--force") {
            a.force = true;
        } else if (o == "--requeue") {
            a.requeue = true;
        } else if (o == "--jobdir" || o == "--frames" || o == "--reyes" || o == "--shot-cache" ||
                   o == "--partition" || o == "--time" || o == "--mem" || o == "--sbatch-arg" ||
                   o == "--status" || o == "--resume" || o == "--cancel") {
            if (!need(i, 1)) return false;
            const std::string v = argv[++i];
            if (o == "--jobdir")
                a.jobDir = v;
            else if (o == "--frames")
                a.frames = v;
            else if (o == "--reyes")
                a.reyes = v;
            else if (o == "--shot-cache")
                a.shotCache = v;
            else if (o == "--partition")
                a.partition = v;
            else if (o == "--time")
                a.timeLimit = v;
            else if (o == "--mem")
                a.memory = v;
            else if (o == "--sbatch-arg")
                a.sbatchArgs.push_back(v);
            else if (o == "--status")
                a.status = v;
            else if (o == "--resume")
                a.resume = v;
            else
                a.cancel = v;
        } else if (o == "--run-task") {
            if (!need(i, 3) || !number(argv[i + 3], a.taskIndex, 0)) return false;
            a.runTask = true;
            a.taskDir = argv[i + 1];
            a.taskJob = argv[i + 2];
            i += 3;
        } else if (o == "--help" || o == "-h") {
            std::fputs(kUsage, stdout);
            std::exit(0);
        } else if (!o.empty() && o[0] == '-') {
            error = "unknown option '" + o + "'";
            return false;
        } else if (a.rib.empty()) {
            a.rib = o;
        } else {
            error = "one shot at a time ('" + a.rib + "' and '" + o + "')";
            return false;
        }
    }
    const int modes =
        !a.rib.empty() + !a.status.empty() + !a.resume.empty() + !a.cancel.empty() + a.runTask;
    if (modes != 1) {
        error = modes ? "give one of: a shot, --status, --resume, --cancel" : "no shot given";
        return false;
    }
    return true;
}

std::string bar(int done, int total) {
    const int width = 30, filled = total ? done * width / total : 0;
    std::string s(size_t(width + 2), '.');
    s.front() = '[';
    s.back() = ']';
    std::fill(s.begin() + 1, s.begin() + 1 + filled, '#');
    return s;
}

// Prints the shot's state; returns it.
ShotStatus printStatus(const ShotPlan& plan, const std::string& jobDir, Engine& engine,
                       bool perFrame) {
    const ShotStatus st = shotStatus(plan, jobDir, engine);
    const int total = int(st.frames.size()), done = st.count(FrameState::Done);
    std::printf("%s %d/%d frames done, %d running, %d failed, %d pending%s%s\n",
                bar(done, total).c_str(), done, total, st.count(FrameState::Running),
                st.count(FrameState::Failed), st.count(FrameState::Pending),
                st.recordPass.empty() ? "" : "; record pass ", st.recordPass.c_str());
    if (perFrame)
        for (const FrameStatus& f : st.frames) {
            const char* name = f.state == FrameState::Done      ? "done"
                               : f.state == FrameState::Running ? "running"
                               : f.state == FrameState::Failed  ? "failed"
                                                                : "pending";
            if (f.state == FrameState::Done)
                std::printf("  frame %d: done, %.2f s\n", f.frame, f.seconds);
            else
                std::printf("  frame %d: %s%s%s\n", f.frame, name, f.detail.empty() ? "" : ": ",
                            f.detail.c_str());
        }
    std::fflush(stdout);
    return st;
}

// Blocks until the engine has nothing left pending or running; 0 if every frame is done.
int waitFor(const ShotPlan& plan, const std::string& jobDir, Engine& engine) {
    int lastDone = -1;
    for (;;) {
        const ShotStatus st = shotStatus(plan, jobDir, engine);
        if (!st.active) break;
        const int done = st.count(FrameState::Done);
        if (done != lastDone) {
            std::printf("%s %d/%d frames done\n", bar(done, int(st.frames.size())).c_str(), done,
                        int(st.frames.size()));
            std::fflush(stdout);
            lastDone = done;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    const ShotStatus st = printStatus(plan, jobDir, engine, true);
    return st.count(FrameState::Done) == int(st.frames.size()) ? 0 : 1;
}

std::vector<int> missingChunks(const ShotPlan& plan, const std::string& jobDir, bool force) {
    std::vector<int> chunks;
    for (int c = 0; c < plan.chunks(); ++c) {
        bool missing = force;
        for (int k = c * plan.chunk; k < std::min(int(plan.frames.size()), (c + 1) * plan.chunk);
             ++k)
            missing = missing || !frameDone(plan.frames[size_t(k)], jobDir);
        if (missing) chunks.push_back(c);
    }
    return chunks;
}

int submitGraph(const ShotPlan& plan, const std::string& jobDir, Engine& engine,
                const std::vector<JobSpec>& graph, bool dryRun, bool wait) {
    if (graph.empty()) {
        std::printf("reyes-submit: every frame of %s is done; nothing to submit\n", jobDir.c_str());
        return 0;
    }
    if (dryRun) {
        std::fputs(engine.describe(graph, jobDir).c_str(), stdout);
        return 0;
    }
    std::string handle, error;
    if (!engine.submit(graph, jobDir, handle, error)) {
        std::fprintf(stderr, "reyes-submit: error: %s\n", error.c_str());
        return 1;
    }
    addSubmission(jobDir, engine.name(), handle);
    size_t tasks = 0;
    for (const JobSpec& j : graph) tasks += j.taskIndices.size();
    std::printf("reyes-submit: %zu frame(s) in %zu task(s) submitted to %s (%s); job folder %s\n",
                plan.frames.size(), tasks, engine.name().c_str(), handle.c_str(), jobDir.c_str());
    std::fflush(stdout);
    return wait ? waitFor(plan, jobDir, engine) : 0;
}

}  // namespace

int main(int argc, char** argv) {
    signal(SIGPIPE, SIG_IGN);
    Args a;
    std::string error;
    if (!parseArgs(argc, argv, a, error)) {
        std::fprintf(stderr, "reyes-submit: error: %s\ntry 'reyes-submit --help' for the options\n",
                     error.c_str());
        return 2;
    }
    if (a.runTask)
        return runTask(fs::absolute(a.taskDir).string(), a.taskJob, a.taskIndex, a.force);

    const std::string existing = !a.status.empty()   ? a.status
                                 : !a.resume.empty() ? a.resume
                                                     : a.cancel;
    if (!existing.empty()) {
        const std::string jobDir = fs::absolute(existing).lexically_normal().string();
        ShotPlan plan;
        if (!loadPlan(plan, jobDir, error)) {
            std::fprintf(stderr, "reyes-submit: error: %s\n", error.c_str());
            return 2;
        }
        auto engine = makeEngine(plan.engine, plan.slots);
        if (!a.status.empty()) {
            if (a.wait) return waitFor(plan, jobDir, *engine);
            const ShotStatus st = printStatus(plan, jobDir, *engine, true);
            return st.count(FrameState::Failed) ? 1 : 0;
        }
        if (!a.cancel.empty()) {
            for (const auto& [name, handle] : submissions(jobDir))
                if (name == engine->name() && !engine->cancel(handle, jobDir, error)) {
                    std::fprintf(stderr, "reyes-submit: error: %s\n", error.c_str());
                    return 1;
                }
            printStatus(plan, jobDir, *engine, false);
            return 0;
        }
        // --resume: what is not done, once nothing of the shot is still queued or running.
        if (shotStatus(plan, jobDir, *engine).active) {
            std::fprintf(
                stderr,
                "reyes-submit: error: tasks of %s are still pending or running; wait for them "
                "or --cancel first\n",
                jobDir.c_str());
            return 1;
        }
        const bool recordPass = a.force || !recordPassDone(plan, jobDir);
        return submitGraph(
            plan, jobDir, *engine,
            shotGraph(plan, jobDir, recordPass, missingCacheChunks(plan, jobDir, a.force),
                      missingChunks(plan, jobDir, a.force), a.force),
            a.dryRun, a.wait);
    }

    ShotPlan plan;
    plan.workingDirectory = fs::current_path().string();
    plan.rib = fs::absolute(a.rib).lexically_normal().string();
    if (!fs::exists(plan.rib)) {
        std::fprintf(stderr, "reyes-submit: error: %s: no such file\n", a.rib.c_str());
        return 2;
    }
    plan.submit = selfPath();
    plan.reyes = a.reyes.empty() ? (fs::path(plan.submit).parent_path() / "reyes").string()
                                 : fs::absolute(a.reyes).string();
    plan.engine = a.engine;
    plan.chunk = a.chunk;
    const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
    plan.slots = a.slots > 0 ? a.slots : std::max(1, a.threads > 0 ? cores / a.threads : 1);
    plan.resources =
        Resources{a.threads, a.memory, a.timeLimit, a.partition, a.sbatchArgs, a.requeue};
    if (a.threads > 0)
        plan.reyesArgs.insert(plan.reyesArgs.end(), {"--threads", std::to_string(a.threads)});
    if (a.xres > 0)
        plan.reyesArgs.insert(plan.reyesArgs.end(),
                              {"--res", std::to_string(a.xres), std::to_string(a.yres)});
    if (!a.shotCache.empty()) plan.shotCache = fs::absolute(a.shotCache).string();
    if (!planFrames(plan, a.frames, error)) {
        std::fprintf(stderr, "reyes-submit: error: %s\n", error.c_str());
        return 1;
    }
    const std::string jobDir =
        fs::absolute(a.jobDir.empty() ? fs::path(plan.rib).stem().string() + ".farm" : a.jobDir)
            .lexically_normal()
            .string();
    if (plan.temporal && plan.shotCache.empty()) plan.shotCache = jobDir + "/shot.tcache";
    auto engine = makeEngine(plan.engine, plan.slots);
    if (a.dryRun) {
        std::printf("# %zu frame(s) of %s, %d per task%s\n", plan.frames.size(), plan.rib.c_str(),
                    plan.chunk,
                    plan.temporal ? "; temporal caching: the record pass first"
                    : !plan.sharedCache.empty()
                        ? "; a shared cache: cache tasks and their merge first"
                        : "");
        std::vector<int> all;
        for (int c = 0; c < plan.chunks(); ++c) all.push_back(c);
        return submitGraph(plan, jobDir, *engine, shotGraph(plan, jobDir, true, all, all, a.force),
                           true, false);
    }
    if (fs::exists(jobDir + "/job.conf")) {
        std::fprintf(
            stderr,
            "reyes-submit: error: %s holds a submitted shot already: --resume or --status it, "
            "or give another --jobdir\n",
            jobDir.c_str());
        return 2;
    }
    for (const char* sub : {"", "/scripts", "/logs", "/stats", "/state", "/cache"})
        fs::create_directories(jobDir + sub);
    if (!savePlan(plan, jobDir, error)) {
        std::fprintf(stderr, "reyes-submit: error: %s\n", error.c_str());
        return 1;
    }
    const bool recordPass = a.force || !recordPassDone(plan, jobDir);
    return submitGraph(
        plan, jobDir, *engine,
        shotGraph(plan, jobDir, recordPass, missingCacheChunks(plan, jobDir, a.force),
                  missingChunks(plan, jobDir, a.force), a.force),
        false, a.wait);
}
