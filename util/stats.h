// Counters and timings of a run, written as JSON by --stats.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <variant>

namespace reyes {

/// Named values; dotted names nest in the JSON ("time.parse_s" -> {"time": {"parse_s": ..}}).
class Stats {
  public:
    void set(const std::string& name, int64_t value);
    void set(const std::string& name, double value);
    void add(const std::string& name, int64_t delta);
    void add(const std::string& name, double delta);
    /// The value of `name`, or 0.
    double get(const std::string& name) const;
    bool has(const std::string& name) const;

    std::string json() const;
    /// Writes json() to `path` (atomically: a temporary file, then a rename).
    bool writeJson(const std::string& path, std::string* error) const;

  private:
    mutable std::mutex mutex_;
    std::map<std::string, std::variant<int64_t, double>> values_;
};

/// Peak resident set size of this process, in bytes.
int64_t peakRssBytes();

/// Wall-clock seconds since construction.
class Stopwatch {
  public:
    Stopwatch() : start_(std::chrono::steady_clock::now()) {}
    double seconds() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    }

  private:
    std::chrono::steady_clock::time_point start_;
};

/// CPU seconds used by this process (all threads).
double processCpuSeconds();

}  // namespace reyes
