#include "progress.h"

#include <algorithm>
#include <cmath>

#include <unistd.h>

namespace reyes {

ProgressBar::ProgressBar(std::FILE* out) : out_(out), terminal_(isatty(fileno(out)) == 1) {}

void ProgressBar::update(double fraction, const std::string& label) {
    fraction = std::clamp(fraction, 0.0, 1.0);
    lastFraction_ = fraction;
    lastLabel_ = label;
    if (!terminal_) {
        int decile = int(fraction * 10);
        if (decile == lastDecile_ || fraction >= 1) return;
        lastDecile_ = decile;
    }
    double now = clock_.seconds();
    if (terminal_ && drawn_ && now - lastDraw_ < 0.1) return;
    lastDraw_ = now;
    draw(fraction, label);
}

void ProgressBar::draw(double fraction, const std::string& label) {
    constexpr int width = 30;
    int filled = int(fraction * width + 0.5);
    std::string bar(size_t(filled), '=');
    bar.resize(width, ' ');
    double elapsed = clock_.seconds();
    char eta[32] = "--:--";
    if (fraction > 0.01 && fraction < 1) {
        int left = int(std::lround(elapsed * (1 - fraction) / fraction));
        std::snprintf(eta, sizeof eta, "%d:%02d", left / 60, left % 60);
    } else if (fraction >= 1) {
        int e = int(std::lround(elapsed));
        std::snprintf(eta, sizeof eta, "%d:%02d", e / 60, e % 60);
    }
    const char* when = fraction >= 1 ? "took" : "ETA";
    if (terminal_)
        std::fprintf(out_, "\r[%s] %3d%% %s %s %s\033[K", bar.c_str(), int(fraction * 100),
                     label.c_str(), when, eta);
    else
        std::fprintf(out_, "reyes: %3d%% %s %s %s\n", int(fraction * 100), label.c_str(), when,
                     eta);
    std::fflush(out_);
    drawn_ = true;
}

void ProgressBar::done() {
    if (finished_) return;
    finished_ = true;
    draw(1.0, lastLabel_);
    if (terminal_) std::fputc('\n', out_);
    std::fflush(out_);
}

}  // namespace reyes
