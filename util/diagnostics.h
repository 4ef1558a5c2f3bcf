// Diagnostics: RISpec's error-handler model (RIE_ codes, severities, print/ignore/abort) with
// compiler-style "FILE:LINE:COL: error: message" lines; the one sink every module reports to
// (the leaves' runtime warnings through runtimeWarning(), below).
#pragma once

#include <cstdarg>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <ostream>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "util/source_loc.h"

namespace reyes {

/// RISpec severities (RIE_INFO .. RIE_SEVERE).
enum class Severity : uint8_t { Info = 0, Warning = 1, Error = 2, Severe = 3 };

/// RISpec 3.2 error codes (ri.h RIE_*), numbered as the specification numbers them.
enum class ErrorCode : uint8_t {
    NoError = 0,
    NoMem = 1,
    System = 2,
    NoFile = 3,
    BadFile = 4,
    Version = 5,
    DiskFull = 6,
    Incapable = 11,
    Unimplement = 12,
    Limit = 13,
    Bug = 14,
    NotStarted = 23,
    Nesting = 24,
    NotOptions = 25,
    NotAttribs = 26,
    NotPrims = 27,
    IllState = 28,
    BadMotion = 29,
    BadSolid = 30,
    BadToken = 41,
    Range = 42,
    Consistency = 43,
    BadHandle = 44,
    NoShader = 45,
    MissingData = 46,
    Syntax = 47,
    Math = 61,
};

/// "RIE_CONSISTENCY" etc.
const char* errorCodeName(ErrorCode code);

/// RISpec's standard error handlers: RiErrorPrint, RiErrorIgnore, RiErrorAbort.
enum class HandlerMode : uint8_t { Print, Ignore, Abort };

struct Diagnostic {
    ErrorCode code;
    Severity severity;
    SourceLoc loc;
    std::string message;
};

/// Thrown by Diagnostics::report when the render must stop: a severe error, or any error under
/// ErrorHandler "abort". The command line maps it to exit status 3.
class RenderAborted : public std::exception {
  public:
    explicit RenderAborted(std::string why) : why_(std::move(why)) {}
    const char* what() const noexcept override { return why_.c_str(); }

  private:
    std::string why_;
};

/// printf into a std::string.
std::string strprintf(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string vstrprintf(const char* fmt, va_list args);

/// How a collecting Diagnostics is made: it prints nothing and keeps the first `keep`
/// diagnostics for whoever reads them (slc, the compiler's tests, a shader binding's warnings
/// that the renderer reports again at the RIB request).
struct Collect {
    size_t keep = 200;
};

/// Collects, counts and prints diagnostics. Thread-safe: render threads report here too.
class Diagnostics {
  public:
    /// Prints to `out` (stderr when null).
    explicit Diagnostics(std::ostream* out = nullptr);
    /// Prints nothing; keeps the first `collect.keep` diagnostics (kept(), lines(), text()).
    explicit Diagnostics(Collect collect);

    void setMode(HandlerMode mode);
    HandlerMode mode() const { return mode_; }
    /// Sets the mode from an ErrorHandler name; false if the name is not a standard handler.
    bool setModeByName(std::string_view name);

    /// Reports one diagnostic. Throws RenderAborted for severe errors, and for errors under
    /// the "abort" handler (after printing).
    void report(ErrorCode code, Severity severity, const SourceLoc& loc, std::string message);
    void error(ErrorCode code, const SourceLoc& loc, const char* fmt, ...)
        __attribute__((format(printf, 4, 5)));
    void warning(ErrorCode code, const SourceLoc& loc, const char* fmt, ...)
        __attribute__((format(printf, 4, 5)));
    void severe(ErrorCode code, const SourceLoc& loc, const char* fmt, ...)
        __attribute__((format(printf, 4, 5)));
    /// A source file's syntax or type error, or warning (RIE_SYNTAX): the shading-language
    /// compiler's.
    void error(const SourceLoc& loc, std::string message) {
        report(ErrorCode::Syntax, Severity::Error, loc, std::move(message));
    }
    void warning(const SourceLoc& loc, std::string message) {
        report(ErrorCode::Syntax, Severity::Warning, loc, std::move(message));
    }

    /// A warning reported the first time `key` is given, never again (thread-safe).
    void warnOnce(const std::string& key, ErrorCode code, const SourceLoc& loc,
                  std::string message);
    void warnOnce(ErrorCode code, const SourceLoc& loc, const std::string& message) {
        warnOnce(message, code, loc, message);
    }

    /// Also hands every diagnostic to `sink` (tests use this to check exact messages).
    void setSink(std::function<void(const Diagnostic&)> sink);
    /// Stops printing after `n` errors (they are still counted); a note says so once.
    void setMaxPrintedErrors(int n) { maxPrinted_ = n; }

    int errorCount() const { return errors_; }
    int warningCount() const { return warnings_; }
    bool aborted() const { return aborted_; }

    /// What a collecting Diagnostics kept, in order; the same as printed lines; and those
    /// lines each ended by a newline, with a note of how many more were not kept.
    std::vector<Diagnostic> kept() const;
    std::vector<std::string> lines() const;
    std::string text() const;

    /// "file:line:col: error: message" as printed.
    static std::string format(const Diagnostic& d);

  private:
    std::ostream* out_;
    bool print_ = true;
    size_t keep_ = 0;
    std::vector<Diagnostic> kept_;
    size_t notKept_ = 0;
    HandlerMode mode_ = HandlerMode::Print;
    std::function<void(const Diagnostic&)> sink_;
    mutable std::mutex mutex_;
    int errors_ = 0;
    int warnings_ = 0;
    int printedErrors_ = 0;
    int maxPrinted_ = 1000;
    bool aborted_ = false;
    std::mutex onceMutex_;
    std::set<std::string> warnedKeys_;
};

/// Where warnings found while rendering go from modules that hold no Diagnostics (shadeops,
/// textures, the ray tracer, the preview): the renderer installs its own for the run; with none
/// installed they are printed to stderr in the same "where: warning: message" form.
/// Returns the one installed before.
Diagnostics* setRuntimeDiagnostics(Diagnostics* diag);
/// Installs `diag` as the runtime diagnostics while it lives (the one before comes back after).
class RuntimeDiagnosticsScope {
  public:
    explicit RuntimeDiagnosticsScope(Diagnostics& diag) : before_(setRuntimeDiagnostics(&diag)) {}
    ~RuntimeDiagnosticsScope() { setRuntimeDiagnostics(before_); }
    RuntimeDiagnosticsScope(const RuntimeDiagnosticsScope&) = delete;
    RuntimeDiagnosticsScope& operator=(const RuntimeDiagnosticsScope&) = delete;

  private:
    Diagnostics* before_;
};

/// A warning at `loc` (an empty location prints as "reyes").
void runtimeWarning(const SourceLoc& loc, const std::string& message);
/// The same, once per `key` in the process (per installed Diagnostics when one is).
void runtimeWarningOnce(const std::string& key, const SourceLoc& loc, const std::string& message);
inline void runtimeWarningOnce(const SourceLoc& loc, const std::string& message) {
    runtimeWarningOnce(message, loc, message);
}

}  // namespace reyes
