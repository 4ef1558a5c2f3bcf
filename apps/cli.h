// The reyes command line: parsed into Options, with the exit-status contract of the README.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace reyes {

/// Exit statuses (a stable contract for scripts and render-farm wranglers).
enum ExitStatus : int {
    kExitOk = 0,          ///< no errors (warnings allowed)
    kExitInputErrors = 1, ///< errors were reported in the input
    kExitUsage = 2,       ///< bad command line
    kExitAborted = 3,     ///< the render was aborted (severe error, ErrorHandler "abort")
};

struct FrameRange {
    int first;
    int last;
};

struct Options {
    std::vector<std::string> inputs;  ///< RIB files; "-" is standard input
    std::string output;               ///< -o
    int xres = 0, yres = 0;           ///< --res
    int threads = 0;                  ///< --threads (0: all cores)
    bool progress = false;
    std::string statsPath;
    bool parseOnly = false;
    bool listFrames = false;  ///< --list-frames: what each frame is and writes, no render
    bool catrib = false;
    bool binary = false;  ///< --catrib output as binary RIB
    bool gzip = false;    ///< --catrib output gzip-compressed
    std::vector<FrameRange> frames;  ///< --frames; empty: all
    bool icachePass = false;  ///< --icache-pass: the shot's record pass only (temporal caching)
    std::string shotCache;    ///< --shot-cache FILE: the shot cache file (over Option "icache")
    bool recordsOnly =
        false;  ///< --records-only: visibility pass and prepass, the cache file, no image
    std::string icacheFile, icacheMode;  ///< --icache-file F, --icache-mode r|w|rw
    bool version = false;
    bool help = false;
    // --preview: splatted indirect light over a G-buffer of the trace scene (book chapter 5)
    bool preview = false;
    std::string previewCache;      ///< --preview-cache FILE.icache
    float previewAccuracy = 0;     ///< --preview-accuracy A (0: twice as loose as the scene's)
    int previewSamples = 512;      ///< --preview-samples N
    int previewRecords = 0;        ///< --preview-records K: at most K new records (0: no limit)
    std::string previewSplatter = "auto";  ///< --preview-splatter auto|gl|cpu
    bool previewMatte = false;             ///< --preview-surfaces matte: Cs mattes, not the shaders
    std::string previewGBuffer = "auto";   ///< --preview-gbuffer auto|rays|gl|reyes
    bool previewPlane = false;     ///< --preview-sampler plane: records by rasterisation (§5.3)

    bool frameSelected(int frame) const;
};

/// Parses argv. On a bad command line returns false with the reason in `error`.
bool parseCommandLine(const std::vector<std::string>& args, Options& options, std::string& error);

/// Parses "A-B", "A", "A-" and comma-separated lists of them.
bool parseFrameRanges(const std::string& text, std::vector<FrameRange>& out);

const char* usageText();

}  // namespace reyes
