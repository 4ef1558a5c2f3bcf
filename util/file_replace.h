// Writing a file whole or not at all: into a temporary beside it, then a rename over it, so
// that a reader (another frame, another process on the farm) never sees half a file.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace reyes {

/// Writes `path` through `write` (false from it, or a failed stream, fails the write);
/// nothing changes at `path` on failure. `error` gets why.
bool replaceFile(const std::string& path, const std::function<bool(std::ostream&)>& write,
                 std::string* error = nullptr);

/// The temporary name a process writes `path` under (unique to the process).
std::string temporaryName(const std::string& path);

/// While one lives, its temporary file is removed if the process is stopped by SIGTERM,
/// SIGINT, SIGHUP or SIGXCPU (a farm's cancel, time limit or preemption) once
/// removeTemporariesOnSignal() is installed: a killed render leaves no half-written file.
class TemporaryFileGuard {
  public:
    explicit TemporaryFileGuard(const std::string& temporary);
    ~TemporaryFileGuard();
    TemporaryFileGuard(const TemporaryFileGuard&) = delete;
    TemporaryFileGuard& operator=(const TemporaryFileGuard&) = delete;

  private:
    int slot_ = -1;
};

/// Installs the handlers (the process then dies of the same signal, after the removal).
void removeTemporariesOnSignal();

}  // namespace reyes
