// ribparse: RIB (RenderMan Interface Bytestream, RISpec 3.2) reader and writer.
// Public interface of the module: the Ri target class, the parser and the writer.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include "params.h"
#include "ri.h"
#include "source.h"
#include "util/diagnostics.h"

namespace reyes {

/// The largest image a Format (or --res) may ask for: at most kMaxImageSide pixels a side and
/// kMaxImagePixels in all (16384 x 16384, about 5 GB of frame buffer). Larger ones are refused
/// with an error, never attempted.
inline constexpr int kMaxImageSide = 65536;
inline constexpr int64_t kMaxImagePixels = int64_t(1) << 28;

struct ParserOptions {
    /// ReadArchive and ArchiveBegin/End are carried out by the parser (off: they are passed
    /// to the target, as a RIB filter wants).
    bool expandArchives = true;
    /// IfBegin/ElseIf/Else/IfEnd are evaluated and false branches skipped (off: passed on).
    bool evaluateConditionals = true;
    /// Block structure, motion blocks, argument ranges and primitive-variable sizes are checked
    /// before the target sees a request (off: any well-formed request is passed on).
    bool validate = true;
    /// The archive search path before any Option "searchpath" "archive" (the reyes command
    /// line sets it from $REYES_ARCHIVE_PATH): ':'-separated, '&' the default (the working
    /// directory), relative folders from the working directory; empty: the default.
    std::string archivePath;
    /// Frames to keep (FrameBegin numbers); null keeps all. Others are skipped unread.
    std::function<bool(int frame)> frameFilter;
    /// Called now and then with the bytes read of the current top-level input and its size
    /// (0 when unknown).
    std::function<void(uint64_t done, uint64_t total)> progress;
};

struct ParseStats {
    uint64_t requests = 0;  ///< requests read from the input (replays of archives not counted)
    uint64_t bytes = 0;     ///< bytes read from files and streams (compressed size for gzip)
    uint64_t files = 0;     ///< files and streams opened, archives included
    uint64_t skipped = 0;   ///< requests skipped by conditionals and frame selection
};

/// Reads RIB (ASCII, binary, gzip-compressed, or mixed) and calls a Ri target. Errors go to
/// the Diagnostics with file:line:col; after an error the parser resumes at the next request.
class RibParser {
public:
    RibParser(Ri& target, Diagnostics& diag, ParserOptions options = {});
    ~RibParser();
    RibParser(const RibParser&) = delete;
    RibParser& operator=(const RibParser&) = delete;

    /// Parses a file ("-" for standard input). False if it could not be opened (reported).
    bool parseFile(const std::string& path);
    /// Parses a stream; `name` is used in diagnostics.
    bool parseStream(std::unique_ptr<ByteSource> source, const std::string& name);
    bool parseString(std::string rib, const std::string& name = "<string>");
    /// Ends the input: reports blocks, conditionals and archive definitions left open (open
    /// blocks are closed for the target).
    void finish();

    /// Reads archive `name` (an inline archive or a file found on the archive search path) now,
    /// into `target`, as the body of a world block: the hook for DelayedReadArchive. Not
    /// thread-safe; returns false if the archive cannot be found (reported at `from`).
    bool readArchive(const std::string& name, Ri& target, const SourceLoc& from);
    /// Reads RIB from `source` the same way (the output of a RunProgram procedural); `name`
    /// is used in diagnostics. Not thread-safe.
    void readInWorld(std::unique_ptr<ByteSource> source, const std::string& name, Ri& target,
                     const SourceLoc& from);

    /// Carries out the Ri calls `calls` makes through the C binding (ri.h) the same way: the
    /// hook for DynamicLoad plug-ins. `name` says where they came from in diagnostics; they are
    /// reported at `from`. Not thread-safe; the calls must come from this thread.
    void callInWorld(const std::string& name, Ri& target, const SourceLoc& from,
                     const std::function<void()>& calls);

    const ParseStats& stats() const;

    struct Impl;

private:
    std::unique_ptr<Impl> impl_;
};

/// Writes requests as RIB: normalised ASCII (one request per line, indented by block,
/// shortest round-trip numbers) or binary (RISpec 3.2 Appendix C), optionally gzip-compressed.
/// Parsing its output gives back the same call sequence.
class RibWriter : public Ri {
public:
    enum class Format { Ascii, Binary };
    RibWriter(std::ostream& out, Format format = Format::Ascii, bool gzip = false);
    ~RibWriter() override;
    /// Flushes (and ends the gzip stream). False if writing failed.
    bool close();
    bool failed() const;

    void unhandled(Request& r) override;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace reyes
