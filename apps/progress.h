// A progress bar with ETA on stderr, redrawn at most ten times a second.
#pragma once

#include <cstdio>
#include <string>

#include "util/stats.h"

namespace reyes {

class ProgressBar {
public:
    /// On a terminal the bar redraws in place; in a log file it prints a line every 10%.
    explicit ProgressBar(std::FILE* out = stderr);
    ~ProgressBar() { done(); }
    /// `fraction` in [0, 1]; `label` says what is being counted ("12.0/40.0 MB").
    void update(double fraction, const std::string& label);
    /// Draws 100% and ends the line (once).
    void done();

private:
    std::FILE* out_;
    Stopwatch clock_;
    double lastDraw_ = -1;
    double lastFraction_ = 0;
    std::string lastLabel_;
    bool drawn_ = false;
    bool finished_ = false;
    bool terminal_ = false;
    int lastDecile_ = -1;
    void draw(double fraction, const std::string& label);
};

}  // namespace reyes
