#include "cli.h"

#include <charconv>
#include <climits>
#include <cstdlib>

#include "ribparse/ribparse.h"

namespace reyes {

namespace {

bool toInt(const std::string& s, int& out) {
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && p == s.data() + s.size();
}

}  // namespace

bool Options::frameSelected(int frame) const {
    if (frames.empty()) return true;
    for (const FrameRange& r : frames)
        if (frame >= r.first && frame <= r.last) return true;
    return false;
}

bool parseFrameRanges(const std::string& text, std::vector<FrameRange>& out) {
    out.clear();
    size_t start = 0;
    while (start <= text.size()) {
        size_t comma = text.find(',', start);
        if (comma == std::string::npos) comma = text.size();
        std::string part = text.substr(start, comma - start);
        start = comma + 1;
        if (part.empty()) return false;
        // A leading '-' belongs to a negative first frame.
        size_t dash = part.find('-', 1);
        FrameRange r;
        if (dash == std::string::npos) {
            if (!toInt(part, r.first)) return false;
            r.last = r.first;
        } else {
            if (!toInt(part.substr(0, dash), r.first)) return false;
            std::string last = part.substr(dash + 1);
            if (last.empty()) r.last = INT_MAX;
            else if (!toInt(last, r.last)) return false;
        }
        if (r.last < r.first) return false;
        out.push_back(r);
    }
    return !out.empty();
}

const char* usageText() {
    return "usage: reyes [options] FILE.rib ...   (- reads standard input)\n"
           "Renders every frame of the RIB files to the displays they name.\n"
           "\n"
           "  -o PATH            file of each frame's main image (its first Display, not a\n"
           "                     shadow pass), typed by the extension (.exr .png .tif); '#4f'\n"
           "                     is the frame number, else several frames are numbered\n"
           "  --res W H          image resolution (overrides Format; not of shadow passes)\n"
           "  --threads N        worker threads (default: all cores)\n"
           "  --frames LIST      frames to render: A-B, A, A- or a comma list of those\n"
           "  --icache-pass      temporal caching (Option \"icache\" \"temporalaccuracy\"):\n"
           "                     run the shot's record pass over every frame and write the\n"
           "                     shot cache file, no images (then --frames renders read it)\n"
           "  --shot-cache FILE  the shot cache file (default: Option \"icache\" \"shotfile\")\n"
           "  --records-only     the irradiance records alone: visibility pass and prepass,\n"
           "                     then the cache file (Option \"icache\" \"file\"); no images\n"
           "  --icache-file F    the cache file over Option \"icache\" \"string file\" ('#'\n"
           "                     numbers it per frame)\n"
           "  --icache-mode M    r, w or rw over Option \"icache\" \"string mode\"\n"
           "  --progress         progress bar with ETA on stderr\n"
           "  --stats PATH.json  write counters and timings as JSON\n"
           "  --parse-only       read and check the RIB without rendering\n"
           "  --list-frames      read the RIB without rendering and print a line per frame:\n"
           "                     number, temporal caching (0/1), shot cache file, the files\n"
           "                     it writes (tab-separated; what reyes-submit plans from)\n"
           "  --catrib           print the RIB as normalised ASCII RIB on stdout\n"
           "  --binary           with --catrib: write binary RIB\n"
           "  --gzip             with --catrib: gzip-compress the output\n"
           "  --preview          fast preview: indirect light splatted from irradiance records\n"
           "                     over the trace scene's visible points (OpenGL, else CPU);\n"
           "                     writes NAME.preview.exr beside each frame's first Display\n"
           "                     (or -o PATH; .png for PNG)\n"
           "  --preview-cache F  start the preview from the records of cache file F\n"
           "  --preview-accuracy A  the preview's accuracy a (default: twice Option \"icache\"\n"
           "                     \"accuracy\": a quarter of the records, more rays each)\n"
           "  --preview-samples N   hemisphere rays per new record (default 512)\n"
           "  --preview-records K   make at most K new records (progressive; 0: no limit)\n"
           "  --preview-sampler rays|plane  new records by ray tracing or by rasterising\n"
           "                     the scene on one plane above each (book 5.3)\n"
           "  --preview-gbuffer auto|rays|gl|reyes  visible points by rays through the trace\n"
           "                     scene, rasterised, or by a REYES pass of the frame (fine\n"
           "                     surfaces, displacement); auto: OpenGL on a GPU, else rays\n"
           "  --preview-surfaces shaders|matte  the scene's own surface shaders at the visible\n"
           "                     points, indirectdiffuse() from the preview's records (default),\n"
           "                     or every surface a matte of its Cs\n"
           "  --preview-splatter auto|gl|cpu  where records are splatted (auto: OpenGL on\n"
           "                     a GPU, the CPU where OpenGL is software or missing)\n"
           "  --version          print the version\n"
           "  --help             print this help\n"
           "\n"
           "Exit status: 0 no errors, 1 errors in the input, 2 bad command line,\n"
           "3 render aborted (severe error or ErrorHandler \"abort\").\n";
}

bool parseCommandLine(const std::vector<std::string>& args, Options& o, std::string& error) {
    auto need = [&](size_t i, size_t count, const std::string& name) {
        if (i + count < args.size()) return true;
        error = name + " needs " + (count == 1 ? "a value" : std::to_string(count) + " values");
        return false;
    };
    bool endOfOptions = false;
    for (size_t i = 1; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (endOfOptions || a == "-" || a.empty() || a[0] != '-') {
            o.inputs.push_back(a);
            continue;
        }
        if (a == "--") {
            endOfOptions = true;
        } else if (a == "-o") {
            if (!need(i, 1, a)) return false;
            o.output = args[++i];
            if (o.output.empty()) {
                error = "-o needs a file name";
                return false;
            }
        } else if (a == "--res") {
            if (!need(i, 2, a)) return false;
            if (!toInt(args[i + 1], o.xres) || !toInt(args[i + 2], o.yres) || o.xres < 1 ||
                o.yres < 1 || o.xres > kMaxImageSide || o.yres > kMaxImageSide) {
                error = "--res needs two positive integers up to 65536, not '" + args[i + 1] +
                        " " + args[i + 2] + "'";
                return false;
            }
            if (int64_t(o.xres) * o.yres > kMaxImagePixels) {
                error = "--res " + args[i + 1] + " " + args[i + 2] + ": more than the " +
                        std::to_string(kMaxImagePixels) + " pixels an image may have";
                return false;
            }
            i += 2;
        } else if (a == "--threads") {
            if (!need(i, 1, a)) return false;
            if (!toInt(args[++i], o.threads) || o.threads < 1 || o.threads > 4096) {
                error = "--threads needs a positive integer, not '" + args[i] + "'";
                return false;
            }
        } else if (a == "--frames") {
            if (!need(i, 1, a)) return false;
            if (!parseFrameRanges(args[++i], o.frames)) {
                error = "--frames needs A-B, A, A- or a comma list of those, not '" + args[i] +
                        "'";
                return false;
            }
        } else if (a == "--icache-pass") {
            o.icachePass = true;
        } else if (a == "--shot-cache") {
            if (!need(i, 1, a)) return false;
            o.shotCache = args[++i];
            if (o.shotCache.empty()) {
                error = "--shot-cache needs a file name";
                return false;
            }
        } else if (a == "--records-only") {
            o.recordsOnly = true;
        } else if (a == "--icache-file" || a == "--icache-mode") {
            if (!need(i, 1, a)) return false;
            const std::string v = args[++i];
            if (a == "--icache-file") {
                if (v.empty()) {
                    error = "--icache-file needs a file name";
                    return false;
                }
                o.icacheFile = v;
            } else {
                if (v != "r" && v != "w" && v != "rw") {
                    error = "--icache-mode takes r, w or rw, not '" + v + "'";
                    return false;
                }
                o.icacheMode = v;
            }
        } else if (a == "--stats") {
            if (!need(i, 1, a)) return false;
            o.statsPath = args[++i];
            if (o.statsPath.empty()) {
                error = "--stats needs a file name";
                return false;
            }
        } else if (a == "--progress") {
            o.progress = true;
        } else if (a == "--parse-only") {
            o.parseOnly = true;
        } else if (a == "--list-frames") {
            o.listFrames = true;
        } else if (a == "--catrib") {
            o.catrib = true;
        } else if (a == "--binary") {
            o.binary = true;
        } else if (a == "--gzip") {
            o.gzip = true;
        } else if (a == "--preview") {
            o.preview = true;
        } else if (a == "--preview-cache") {
            if (!need(i, 1, a)) return false;
            o.previewCache = args[++i];
            o.preview = true;
        } else if (a == "--preview-accuracy") {
            if (!need(i, 1, a)) return false;
            char* end = nullptr;
            const std::string& v = args[++i];
            o.previewAccuracy = std::strtof(v.c_str(), &end);
            if (v.empty() || *end || !(o.previewAccuracy > 0) || o.previewAccuracy > 100) {
                error = "--preview-accuracy needs a positive number, not '" + v + "'";
                return false;
            }
            o.preview = true;
        } else if (a == "--preview-samples" || a == "--preview-records") {
            if (!need(i, 1, a)) return false;
            int n = 0;
            const bool samples = a == "--preview-samples";
            if (!toInt(args[++i], n) || n < (samples ? 4 : 0) || n > (samples ? 65536 : INT_MAX)) {
                error = a + (samples ? " needs an integer from 4 to 65536" : " needs a non-negative integer") +
                        ", not '" + args[i] + "'";
                return false;
            }
            (samples ? o.previewSamples : o.previewRecords) = n;
            o.preview = true;
        } else if (a == "--preview-sampler") {
            if (!need(i, 1, a)) return false;
            const std::string& v = args[++i];
            if (v != "rays" && v != "plane") {
                error = "--preview-sampler needs rays or plane, not '" + v + "'";
                return false;
            }
            o.previewPlane = v == "plane";
            o.preview = true;
        } else if (a == "--preview-gbuffer") {
            if (!need(i, 1, a)) return false;
            const std::string& v = args[++i];
            if (v != "auto" && v != "gl" && v != "rays" && v != "reyes") {
                error = "--preview-gbuffer needs auto, rays, gl or reyes, not '" + v + "'";
                return false;
            }
            o.previewGBuffer = v;
            o.preview = true;
        } else if (a == "--preview-splatter") {
            if (!need(i, 1, a)) return false;
            const std::string& v = args[++i];
            if (v != "auto" && v != "gl" && v != "cpu") {
                error = "--preview-splatter needs auto, gl or cpu, not '" + v + "'";
                return false;
            }
            o.previewSplatter = v;
            o.preview = true;
        } else if (a == "--preview-surfaces") {
            if (!need(i, 1, a)) return false;
            const std::string& v = args[++i];
            if (v != "shaders" && v != "matte") {
                error = "--preview-surfaces needs shaders or matte, not '" + v + "'";
                return false;
            }
            o.previewMatte = v == "matte";
            o.preview = true;
        } else if (a == "--version") {
            o.version = true;
        } else if (a == "--help" || a == "-h") {
            o.help = true;
        } else {
            error = "unknown option '" + a + "'";
            return false;
        }
    }
    if (o.help || o.version) return true;
    if ((o.binary || o.gzip) && !o.catrib) {
        error = "--binary and --gzip go with --catrib";
        return false;
    }
    if (o.preview && (o.catrib || o.parseOnly)) {
        error = "--preview cannot be combined with --catrib or --parse-only";
        return false;
    }
    if (o.recordsOnly && (o.catrib || o.parseOnly || o.preview || o.icachePass || o.listFrames)) {
        error =
            "--records-only cannot be combined with --catrib, --parse-only, --preview, "
            "--icache-pass or --list-frames";
        return false;
    }
    if (o.listFrames && (o.catrib || o.parseOnly || o.preview || o.icachePass)) {
        error =
            "--list-frames cannot be combined with --catrib, --parse-only, --preview or "
            "--icache-pass";
        return false;
    }
    if (o.catrib && o.parseOnly) {
        error = "--catrib and --parse-only cannot be combined";
        return false;
    }
    if (o.inputs.empty()) {
        error = "no input files (use - for standard input)";
        return false;
    }
    return true;
}

}  // namespace reyes
