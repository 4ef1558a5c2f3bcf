#include "util/stats.h"

#include <sys/resource.h>
#include <time.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <vector>

#include "util/file_replace.h"

namespace reyes {

void Stats::set(const std::string& name, int64_t value) {
    std::lock_guard lock(mutex_);
    values_[name] = value;
}

void Stats::set(const std::string& name, double value) {
    std::lock_guard lock(mutex_);
    values_[name] = value;
}

void Stats::add(const std::string& name, int64_t delta) {
    std::lock_guard lock(mutex_);
    auto& v = values_[name];
    if (auto* i = std::get_if<int64_t>(&v))
        *i += delta;
    else
        v = std::get<double>(v) + double(delta);
}

void Stats::add(const std::string& name, double delta) {
    std::lock_guard lock(mutex_);
    auto it = values_.find(name);
    double old = 0;
    if (it != values_.end()) old = std::visit([](auto x) { return double(x); }, it->second);
    values_[name] = old + delta;
}

double Stats::get(const std::string& name) const {
    std::lock_guard lock(mutex_);
    auto it = values_.find(name);
    if (it == values_.end()) return 0;
    return std::visit([](auto x) { return double(x); }, it->second);
}

bool Stats::has(const std::string& name) const {
    std::lock_guard lock(mutex_);
    return values_.count(name) > 0;
}

namespace {

std::vector<std::string> splitName(const std::string& name) {
    std::vector<std::string> parts;
    size_t start = 0;
    for (;;) {
        size_t dot = name.find('.', start);
        parts.push_back(name.substr(start, dot - start));
        if (dot == std::string::npos) return parts;
        start = dot + 1;
    }
}

std::string jsonNumber(const std::variant<int64_t, double>& v) {
    char buf[64];
    if (auto* i = std::get_if<int64_t>(&v)) {
        auto [p, ec] = std::to_chars(buf, buf + sizeof buf, *i);
        return std::string(buf, p);
    }
    double d = std::get<double>(v);
    if (!std::isfinite(d)) return "null";
    auto [p, ec] = std::to_chars(buf, buf + sizeof buf, d);
    return std::string(buf, p);
}

}  // namespace

std::string Stats::json() const {
    std::lock_guard lock(mutex_);
    // values_ is sorted, so names sharing a prefix are adjacent: open and close objects as the
    // path changes.
    std::string out = "{";
    std::vector<std::string> open;
    bool first = true;
    for (const auto& [name, value] : values_) {
        std::vector<std::string> parts = splitName(name);
        size_t common = 0;
        while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common])
            ++common;
        while (open.size() > common) {
            out += "}";
            open.pop_back();
        }
        for (size_t i = open.size(); i + 1 < parts.size(); ++i) {
            out += first ? "\n" : ",\n";
            out.append(2 * (i + 1), ' ');
            out += "\"" + parts[i] + "\": {";
            open.push_back(parts[i]);
            first = true;
        }
        out += first ? "\n" : ",\n";
        out.append(2 * (open.size() + 1), ' ');
        out += "\"" + parts.back() + "\": " + jsonNumber(value);
        first = false;
    }
    while (!open.empty()) {
        out += "}";
        open.pop_back();
    }
    out += "\n}\n";
    return out;
}

bool Stats::writeJson(const std::string& path, std::string* error) const {
    return replaceFile(
        path, [this](std::ostream& f) { return bool(f << json()); }, error);
}

int64_t peakRssBytes() {
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) != 0) return 0;
    return int64_t(ru.ru_maxrss) * 1024;
}

double processCpuSeconds() {
    timespec ts;
    if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts) != 0) return 0;
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

}  // namespace reyes
