#include "util/diagnostics.h"

#include <atomic>
#include <cstdio>
#include <iostream>

namespace reyes {

std::string SourceLoc::str() const {
    if (!file) return {};
    return strprintf("%s:%d:%d", file->c_str(), line, col);
}

const std::string& SourceLoc::fileName() const {
    static const std::string none;
    return file ? *file : none;
}

const char* errorCodeName(ErrorCode code) {
    switch (code) {
        case ErrorCode::NoError:
            return "RIE_NOERROR";
        case ErrorCode::NoMem:
            return "RIE_NOMEM";
        case ErrorCode::System:
            return "RIE_SYSTEM";
        case ErrorCode::NoFile:
            return "RIE_NOFILE";
        case ErrorCode::BadFile:
            return "RIE_BADFILE";
        case ErrorCode::Version:
            return "RIE_VERSION";
        case ErrorCode::DiskFull:
            return "RIE_DISKFULL";
        case ErrorCode::Incapable:
            return "RIE_INCAPABLE";
        case ErrorCode::Unimplement:
            return "RIE_UNIMPLEMENT";
        case ErrorCode::Limit:
            return "RIE_LIMIT";
        case ErrorCode::Bug:
            return "RIE_BUG";
        case ErrorCode::NotStarted:
            return "RIE_NOTSTARTED";
        case ErrorCode::Nesting:
            return "RIE_NESTING";
        case ErrorCode::NotOptions:
            return "RIE_NOTOPTIONS";
        case ErrorCode::NotAttribs:
            return "RIE_NOTATTRIBS";
        case ErrorCode::NotPrims:
            return "RIE_NOTPRIMS";
        case ErrorCode::IllState:
            return "RIE_ILLSTATE";
        case ErrorCode::BadMotion:
            return "RIE_BADMOTION";
        case ErrorCode::BadSolid:
            return "RIE_BADSOLID";
        case ErrorCode::BadToken:
            return "RIE_BADTOKEN";
        case ErrorCode::Range:
            return "RIE_RANGE";
        case ErrorCode::Consistency:
            return "RIE_CONSISTENCY";
        case ErrorCode::BadHandle:
            return "RIE_BADHANDLE";
        case ErrorCode::NoShader:
            return "RIE_NOSHADER";
        case ErrorCode::MissingData:
            return "RIE_MISSINGDATA";
        case ErrorCode::Syntax:
            return "RIE_SYNTAX";
        case ErrorCode::Math:
            return "RIE_MATH";
    }
    return "RIE_UNKNOWN";
}

std::string vstrprintf(const char* fmt, va_list args) {
    char small[512];
    va_list copy;
    va_copy(copy, args);
    int n = std::vsnprintf(small, sizeof small, fmt, copy);
    va_end(copy);
    if (n < 0) return {};
    if (size_t(n) < sizeof small) return std::string(small, size_t(n));
    std::string big(size_t(n) + 1, '\0');
    std::vsnprintf(big.data(), big.size(), fmt, args);
    big.resize(size_t(n));
    return big;
}

std::string strprintf(const char* fmt, ...) {
    va_list args;
    va_start(args, fmt);
    std::string s = vstrprintf(fmt, args);
    va_end(args);
    return s;
}

Diagnostics::Diagnostics(std::ostream* out) : out_(out ? out : &std::cerr) {}

Diagnostics::Diagnostics(Collect collect) : out_(&std::cerr), print_(false), keep_(collect.keep) {}

std::vector<Diagnostic> Diagnostics::kept() const {
    std::lock_guard lock(mutex_);
    return kept_;
}

std::vector<std::string> Diagnostics::lines() const {
    std::vector<std::string> out;
    for (const Diagnostic& d : kept()) out.push_back(format(d));
    return out;
}

std::string Diagnostics::text() const {
    std::string out;
    for (const std::string& line : lines()) out += line + "\n";
    std::lock_guard lock(mutex_);
    if (notKept_ > 0) out += std::to_string(notKept_) + " more not shown\n";
    return out;
}

void Diagnostics::setMode(HandlerMode mode) {
    std::lock_guard lock(mutex_);
    mode_ = mode;
}

bool Diagnostics::setModeByName(std::string_view name) {
    // PRMan's "printonce" prints each message once; repeated messages are already folded here.
    if (name == "print" || name == "printonce")
        setMode(HandlerMode::Print);
    else if (name == "ignore")
        setMode(HandlerMode::Ignore);
    else if (name == "abort")
        setMode(HandlerMode::Abort);
    else
        return false;
    return true;
}

void Diagnostics::setSink(std::function<void(const Diagnostic&)> sink) {
    std::lock_guard lock(mutex_);
    sink_ = std::move(sink);
}

std::string Diagnostics::format(const Diagnostic& d) {
    const char* kind = d.severity == Severity::Info      ? "note"
                       : d.severity == Severity::Warning ? "warning"
                                                         : "error";
    std::string where = d.loc.str();
    if (where.empty()) where = "reyes";
    return where + ": " + kind + ": " + d.message;
}

void Diagnostics::report(ErrorCode code, Severity severity, const SourceLoc& loc,
                         std::string message) {
    Diagnostic d{code, severity, loc, std::move(message)};
    bool abort = false;
    {
        std::lock_guard lock(mutex_);
        if (severity >= Severity::Error)
            ++errors_;
        else if (severity == Severity::Warning)
            ++warnings_;
        abort = severity == Severity::Severe ||
                (severity >= Severity::Error && mode_ == HandlerMode::Abort);
        // "ignore" silences errors and warnings but never the reason for an abort.
        bool print = mode_ != HandlerMode::Ignore || abort;
        if (print && severity >= Severity::Error && !abort) {
            if (printedErrors_ == maxPrinted_ && print_) {
                *out_ << "reyes: note: more than " << maxPrinted_
                      << " errors; further errors are counted but not printed\n";
            }
            print = printedErrors_++ < maxPrinted_;
        }
        if (print && print_) *out_ << format(d) << '\n' << std::flush;
        if (sink_) sink_(d);
        if (kept_.size() < keep_)
            kept_.push_back(d);
        else if (keep_ > 0)
            ++notKept_;
        if (abort) aborted_ = true;
    }
    if (abort) {
        throw RenderAborted(format(d));
    }
}

#define REYES_REPORT(sev)                        \
    va_list args;                                \
    va_start(args, fmt);                         \
    std::string message = vstrprintf(fmt, args); \
    va_end(args);                                \
    report(code, sev, loc, std::move(message));

void Diagnostics::error(ErrorCode code, const SourceLoc& loc, const char* fmt, ...) {
    REYES_REPORT(Severity::Error)
}
void Diagnostics::warning(ErrorCode code, const SourceLoc& loc, const char* fmt, ...) {
    REYES_REPORT(Severity::Warning)
}
void Diagnostics::severe(ErrorCode code, const SourceLoc& loc, const char* fmt, ...) {
    REYES_REPORT(Severity::Severe)
}
#undef REYES_REPORT

void Diagnostics::warnOnce(const std::string& key, ErrorCode code, const SourceLoc& loc,
                           std::string message) {
    {
        std::lock_guard lock(onceMutex_);
        if (!warnedKeys_.insert(key).second) return;
    }
    report(code, Severity::Warning, loc, std::move(message));
}

namespace {
std::atomic<Diagnostics*> runtimeSink{nullptr};
std::mutex runtimeOnceMutex;
std::set<std::string> runtimeOnceKeys;  // (with no sink installed)
}  // namespace

Diagnostics* setRuntimeDiagnostics(Diagnostics* diag) {
    return runtimeSink.exchange(diag);
}

void runtimeWarning(const SourceLoc& loc, const std::string& message) {
    if (Diagnostics* d = runtimeSink.load()) {
        d->report(ErrorCode::NoError, Severity::Warning, loc, message);
        return;
    }
    const std::string line =
        Diagnostics::format(Diagnostic{ErrorCode::NoError, Severity::Warning, loc, message});
    std::fprintf(stderr, "%s\n", line.c_str());
}

void runtimeWarningOnce(const std::string& key, const SourceLoc& loc, const std::string& message) {
    if (Diagnostics* d = runtimeSink.load()) {
        d->warnOnce(key, ErrorCode::NoError, loc, message);
        return;
    }
    {
        std::lock_guard lock(runtimeOnceMutex);
        if (!runtimeOnceKeys.insert(key).second) return;
    }
    runtimeWarning(loc, message);
}

}  // namespace reyes
