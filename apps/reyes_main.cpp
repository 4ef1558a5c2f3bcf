// reyes: the command-line renderer.
#include <signal.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <new>
#include <set>
#include <thread>

#include "apps/cli.h"
#include "apps/progress.h"
#include "reyes/irradiance_driver.h"
#include "reyes/overrides.h"
#include "reyes/preview_render.h"
#include "reyes/renderer.h"
#include "reyes/scene.h"
#include "ribparse/ribparse.h"
#include "util/file_replace.h"
#include "util/stats.h"

#ifndef REYES_VERSION
#define REYES_VERSION "0.0.0"
#endif

using namespace reyes;

namespace {

// The target behind --parse-only: every request has been read and checked by the time it
// arrives; nothing is rendered.
class CheckOnly : public Ri {};

// Where a frame's preview goes: where -o put the frame (`output`), else beside its first
// Display with ".preview" before the extension (never over the final render).
std::string previewPath(const FrameScene& frame, const std::string& output) {
    if (!output.empty()) return substituteFrame(output, frame.frameNumber);
    std::string name =
        frame.options.displays.empty() ? "preview.exr" : frame.options.displays[0].name;
    const size_t slash = name.find_last_of('/');
    const size_t dot = name.find_last_of('.');
    std::string ext = ".exr";
    if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
        if (name.substr(dot) == ".png") ext = ".png";
        name = name.substr(0, dot);
    }
    return name + ".preview" + ext;
}

void previewFrame(FrameScene& frame, Diagnostics& diag, const RenderSettings& settings,
                  const Options& opt, const std::string& output) {
    PreviewOptions po;
    po.accuracy = opt.previewAccuracy;
    po.cacheFile = opt.previewCache;
    po.samples = opt.previewSamples;
    po.maxNewRecords = size_t(opt.previewRecords);
    po.gbuffer = opt.previewGBuffer == "gl"      ? GBufferSource::OpenGL
                 : opt.previewGBuffer == "rays"  ? GBufferSource::Rays
                 : opt.previewGBuffer == "reyes" ? GBufferSource::Reyes
                                                 : GBufferSource::Automatic;
    po.splatter = opt.previewSplatter == "gl"    ? preview::SplatterChoice::OpenGL
                  : opt.previewSplatter == "cpu" ? preview::SplatterChoice::Cpu
                                                 : preview::SplatterChoice::Automatic;
    po.planeSampling = opt.previewPlane;
    po.shadeSurfaces = !opt.previewMatte;
    PreviewResult r = renderPreview(frame, diag, settings, po);
    const std::string path = previewPath(frame, output);
    std::string error;
    if (!writePreview(r, frame, path, error)) {
        diag.report(ErrorCode::System, Severity::Error, SourceLoc{}, "preview: " + error);
        return;
    }
    std::fprintf(
        stderr,
        "reyes: preview of frame %d: %s (%s): %zu records (%zu loaded, %zu made), "
        "%zu pixels uncovered; G-buffer %.2f s, records %.2f s, splatting %.3f s, finding misses "
        "%.2f s, shading %.2f s, total %.2f s\n",
        frame.frameNumber, path.c_str(), r.splatter.c_str(), r.records, r.loadedRecords,
        r.fill.created, r.image.uncovered, r.gbufferSeconds, r.fill.createSeconds,
        r.fill.splatSeconds + r.finalSplatSeconds, r.fill.scanSeconds, r.shadeSeconds,
        r.totalSeconds);
}

// --list-frames: one tab-separated line per frame (number, temporal caching on, the shot
// cache file or "-", the irradiance cache file or "-" and its mode, whether it writes a depth
// or shadow map, then the files its displays write), for the farm's planning.
void listFrame(const FrameScene& frame, const std::string& shotCacheOverride) {
    const RenderOptions& o = frame.options;
    auto value = [&](const char* name) -> const Param* {
        auto it = o.values.find(std::string("icache:") + name);
        return it == o.values.end() ? nullptr : &it->second;
    };
    bool temporal = false;
    if (const auto* v = value("temporalaccuracy"))
        temporal = (!v->floats.empty() && v->floats[0] > 0) || (!v->ints.empty() && v->ints[0] > 0);
    std::string shotFile = shotCacheOverride;
    if (const auto* v = value("shotfile"); shotFile.empty() && v && !v->strings.empty())
        shotFile = v->strings[0];
    std::string cacheFile = "-", cacheMode = "w";
    if (const auto* v = value("file"); v && !v->strings.empty() && !v->strings[0].empty())
        cacheFile = substituteFrame(v->strings[0], frame.frameNumber);
    if (const auto* v = value("mode"); v && !v->strings.empty()) cacheMode = v->strings[0];
    // A pass: the frame writes a depth or shadow map (what later frames, or a MakeShadow
    // between frames, read).
    bool pass = false;
    std::string outputs;
    if (o.hider == "photon") {
        // A photon pass writes no image: its outputs are the photon maps the surfaces name,
        // which later frames read.
        pass = true;
        std::set<std::string> maps;
        for (const FramePrimitive& fp : frame.primitives)
            for (const char* which : {"photon:globalmap", "photon:causticmap"})
                if (auto it = fp.context->attrs->values.find(which);
                    it != fp.context->attrs->values.end() && !it->second.strings.empty() &&
                    !it->second.strings[0].empty())
                    maps.insert(it->second.strings[0]);
        for (const std::string& m : maps) outputs += "\t" + m;
    }
    for (DisplaySpec d : o.displays) {
        if (o.hider == "photon" || isScreenDisplay(d.type) || d.type == "null") continue;
        pass = pass || d.type == "zfile" || d.type == "shadow";
        outputs += "\t" + substituteFrame(d.name, frame.frameNumber);
    }
    const std::string line = std::to_string(frame.frameNumber) + "\t" + (temporal ? "1" : "0") +
                             "\t" + (shotFile.empty() ? "-" : shotFile) + "\t" + cacheFile + "\t" +
                             cacheMode + "\t" + (pass ? "1" : "0") + outputs;
    std::printf("%s\n", line.c_str());
}

// --list-frames: notes (and skips: nothing is made while listing) the requests that make
// textures, shadow or environment maps from the frames' pictures: such a shot's frames feed
// each other.
class MakeWatcher : public RiForwarder {
  public:
    using RiForwarder::RiForwarder;
    bool made = false;
    void MakeTexture(const std::string&, const std::string&, const std::string&, const std::string&,
                     const std::string&, float, float, ParamList&) override {
        made = true;
    }
    void MakeBump(const std::string&, const std::string&, const std::string&, const std::string&,
                  const std::string&, float, float, ParamList&) override {
        made = true;
    }
    void MakeLatLongEnvironment(const std::string&, const std::string&, const std::string&, float,
                                float, ParamList&) override {
        made = true;
    }
    void MakeCubeFaceEnvironment(const std::string&, const std::string&, const std::string&,
                                 const std::string&, const std::string&, const std::string&,
                                 const std::string&, float, const std::string&, float, float,
                                 ParamList&) override {
        made = true;
    }
    void MakeShadow(const std::string&, const std::string&, ParamList&) override { made = true; }
    void MakeOcclusion(const Strings&, const std::string&, ParamList&) override { made = true; }
};

std::string megabytes(uint64_t bytes) {
    return strprintf("%.1f MB", double(bytes) / 1e6);
}

int run(const Options& opt) {
    Stopwatch total;
    Diagnostics diag(&std::cerr);
    RuntimeDiagnosticsScope runtime(diag);  // the leaves' warnings (shaders, textures, previews)
    Stats stats;
    const bool render = !opt.parseOnly && !opt.catrib && !opt.listFrames;
    std::unique_ptr<ProgressBar> bar;
    if (opt.progress) bar = std::make_unique<ProgressBar>();

    RenderSettings settings;
    settings.threads = opt.threads;
    settings.stats = &stats;
    // The session's irradiance driver: one for every frame of the run (each frame still
    // begins it from its own Option "icache"; records cross frames through cache files).
    IrradianceDriver irradiance;
    settings.irradiance = &irradiance;
    int currentFrame = 0;
    if (bar)
        settings.progress = [&](int done, int total) {
            bar->update(double(done) / double(std::max(total, 1)),
                        strprintf("frame %d: %d/%d buckets", currentFrame, done, total));
        };
    // -o and --res: on each finished frame for a render (the whole frame is known there: a
    // shadow pass is spared), at the requests for --catrib.
    const RenderOverrides overrides{opt.output, opt.xres, opt.yres};
    FrameOverrides frameOverrides(overrides, diag);
    // Temporal caching: the shot's records, made by a record pass over every frame (in
    // frame order) before any frame renders from them.
    ShotCache shot;
    irradiance.setShot(opt.preview ? nullptr : &shot,
                       opt.icachePass);  // (previews: a cache per frame)
    if (!opt.shotCache.empty()) irradiance.setShotFileOverride(opt.shotCache);
    irradiance.setCacheFileOverride(opt.icacheFile, opt.icacheMode);
    settings.recordsOnly = opt.recordsOnly;
    std::unique_ptr<RibWriter> writer;
    if (opt.catrib)
        writer = std::make_unique<RibWriter>(
            std::cout, opt.binary ? RibWriter::Format::Binary : RibWriter::Format::Ascii, opt.gzip);
    int64_t framesRendered = 0;
    ParseStats ps;
    // One reading of the input: `recordPass` runs the shot's record pass over every frame
    // (--frames does not apply: later frames need the records of earlier ones).
    auto parseAll = [&](bool recordPass) {
        std::unique_ptr<Ri> sink;
        SceneBuilder* builder = nullptr;
        if (render) {
            auto b = std::make_unique<SceneBuilder>(diag, [&](FrameScene& frame) {
                currentFrame = frame.frameNumber;
                const std::string output = frameOverrides.apply(frame);
                if (opt.preview && !recordPass) {
                    previewFrame(frame, diag, settings, opt, output);
                    return;
                }
                renderFrame(frame, diag, settings);
                if (bar) bar->done();
                if (opt.progress && !bar)
                    std::fprintf(stderr, "reyes: frame %d %s\n", currentFrame,
                                 recordPass ? "recorded" : "done");
            });
            builder = b.get();
            sink = std::move(b);
        } else if (opt.listFrames) {
            auto b = std::make_unique<SceneBuilder>(diag, [&](FrameScene& frame) {
                frameOverrides.apply(frame);
                listFrame(frame, opt.shotCache);
            });
            builder = b.get();
            sink = std::move(b);
        } else if (!writer) {
            sink = std::make_unique<CheckOnly>();
        }
        std::unique_ptr<MakeWatcher> watcher;
        if (opt.listFrames) watcher = std::make_unique<MakeWatcher>(*sink);
        Ri& target = writer    ? static_cast<Ri&>(*writer)
                     : watcher ? static_cast<Ri&>(*watcher)
                               : *sink;
        OverrideFilter filter(target, opt.catrib ? overrides : RenderOverrides{});
        ParserOptions po;
        if (opt.catrib) {
            // A RIB filter: keep archives, conditionals and everything else as written.
            po.expandArchives = false;
            po.evaluateConditionals = false;
            po.validate = false;
        }
        // As RMAN_ARCHIVEPATH does for PRMan ('&' the default, the working directory).
        if (const char* path = std::getenv("REYES_ARCHIVE_PATH")) po.archivePath = path;
        if (!opt.frames.empty() && !recordPass)
            po.frameFilter = [&opt](int f) { return opt.frameSelected(f); };
        // The record pass for --frames: the records valid at the last frame selected are born
        // at most delta t_max frames before it and expire (get their replacement, eq. 6.7) at
        // most delta t_max after; frames past that change nothing the selected ones read.
        if (!opt.frames.empty() && recordPass && !opt.icachePass) {
            int last = opt.frames.front().last;
            for (const FrameRange& r : opt.frames) last = std::max(last, r.last);
            po.frameFilter = [&shot, last](int f) {  // ("5-": INT_MAX, all of them)
                return shot.empty() ||
                       int64_t(f) <= int64_t(last) + int64_t(shot.settings.maxLifespan);
            };
        }
        if (bar && !render) {
            po.progress = [&bar](uint64_t done, uint64_t size) {
                if (size > 0)
                    bar->update(double(done) / double(size),
                                megabytes(done) + "/" + megabytes(size));
            };
        }
        RibParser parser(filter, diag, po);
        if (builder) builder->setParser(&parser);
        for (const std::string& input : opt.inputs) parser.parseFile(input);
        parser.finish();
        framesRendered = int64_t(filter.framesRendered());
        if (watcher && watcher->made) std::printf("#makes\t1\n");  // textures made between frames
        ps = parser.stats();
    };
    auto saveShot = [&] {
        const std::string& file = irradiance.shotFile();
        std::string why;
        if (!file.empty() && !shot.empty() && !shot.save(file, &why))
            diag.report(ErrorCode::System, Severity::Error, SourceLoc{}, "icache: " + why);
    };
    Stopwatch parseClock;
    if (opt.icachePass && render) {
        parseAll(true);
        if (shot.empty())
            diag.report(ErrorCode::BadToken, Severity::Warning, SourceLoc{},
                        "--icache-pass: no frame has temporal caching on (Option \"icache\" "
                        "\"float temporalaccuracy\" above 0): nothing recorded");
        else if (irradiance.shotFile().empty())
            diag.report(ErrorCode::BadToken, Severity::Error, SourceLoc{},
                        "--icache-pass: no shot cache file (Option \"icache\" \"string shotfile\" "
                        "or --shot-cache FILE)");
        saveShot();
    } else {
        try {
            parseAll(false);
        } catch (const ShotPassNeeded& why) {
            // The shot's records first (written to its file when one is named), then the
            // frames again, from them.
            if (opt.progress) std::fprintf(stderr, "reyes: %s: running it\n", why.what());
            irradiance.setShot(&shot, true);
            parseAll(true);
            saveShot();
            irradiance.setShot(&shot, false);
            irradiance.setShotPassDone();
            parseAll(false);
        }
    }
    // Rendering happens inside parsing (at each WorldEnd): parse time is the rest.
    double parseSeconds = parseClock.seconds() - stats.get("time.render_s") -
                          stats.get("time.output_s") - stats.get("time.temporal_record_pass_s");
    if (bar) bar->done();

    if (writer && !writer->close()) {
        if (errno != EPIPE)
            diag.report(ErrorCode::System, Severity::Error, SourceLoc{},
                        "cannot write the RIB output");
    }

    stats.set("frames", framesRendered);
    stats.set("threads",
              int64_t(opt.threads > 0 ? opt.threads : int(std::thread::hardware_concurrency())));
    stats.set("time.parse_s", parseSeconds);
    stats.set("time.total_s", total.seconds());
    stats.set("time.cpu_s", processCpuSeconds());
    stats.set("memory.peak_rss_bytes", peakRssBytes());
    stats.set("ribparse.requests", int64_t(ps.requests));
    stats.set("ribparse.bytes", int64_t(ps.bytes));
    stats.set("ribparse.files", int64_t(ps.files));
    stats.set("ribparse.skipped", int64_t(ps.skipped));
    stats.set("diagnostics.errors", int64_t(diag.errorCount()));
    stats.set("diagnostics.warnings", int64_t(diag.warningCount()));
    if (!opt.statsPath.empty()) {
        std::string why;
        if (!stats.writeJson(opt.statsPath, &why)) {
            diag.report(ErrorCode::System, Severity::Error, SourceLoc{}, "--stats: " + why);
        }
    }
    return diag.errorCount() > 0 ? kExitInputErrors : kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
    // A closed output pipe (reyes --catrib f.rib | head) is an ordinary end, not a signal death.
    signal(SIGPIPE, SIG_IGN);
    // A cancelled or pre-empted render (the farm's SIGTERM, ^C) leaves no half-written image.
    removeTemporariesOnSignal();
    std::ios::sync_with_stdio(false);
    std::vector<std::string> args(argv, argv + argc);
    Options opt;
    std::string error;
    if (!parseCommandLine(args, opt, error)) {
        std::fprintf(stderr, "reyes: error: %s\n%s", error.c_str(),
                     "try 'reyes --help' for the options\n");
        return kExitUsage;
    }
    if (opt.help) {
        std::fputs(usageText(), stdout);
        return kExitOk;
    }
    if (opt.version) {
        std::printf("reyes %s (RISpec 3.2 RIB reader; C++20)\n", REYES_VERSION);
        return kExitOk;
    }
    std::unique_ptr<tbb::global_control> threads;
    if (opt.threads > 0)
        threads = std::make_unique<tbb::global_control>(
            tbb::global_control::max_allowed_parallelism, size_t(opt.threads));
    try {
        return run(opt);
    } catch (const RenderAborted& e) {
        std::fprintf(stderr, "reyes: render aborted\n");
        return kExitAborted;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "reyes: error: out of memory; render aborted\n");
        return kExitAborted;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "reyes: error: internal error: %s; render aborted\n", e.what());
        return kExitAborted;
    }
}
