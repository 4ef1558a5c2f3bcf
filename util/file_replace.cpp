#include "util/file_replace.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace reyes {

namespace {

// The temporaries being written, in fixed slots a signal handler may read: a slot's state
// goes free (0) -> claimed (1) -> ready (2) -> free; the handler unlinks the ready ones.
constexpr int kSlots = 64;
constexpr size_t kPathMax = 1024;
std::atomic<int> slotState[kSlots];
char slotPath[kSlots][kPathMax];

void onSignal(int sig) {
    for (int i = 0; i < kSlots; ++i)
        if (slotState[i].load() == 2) unlink(slotPath[i]);
    signal(sig, SIG_DFL);
    raise(sig);
}

}  // namespace

std::string temporaryName(const std::string& path) {
    return path + ".tmp" + std::to_string(getpid());
}

TemporaryFileGuard::TemporaryFileGuard(const std::string& temporary) {
    if (temporary.size() >= kPathMax) return;  // (left to the writer's own cleanup)
    for (int i = 0; i < kSlots; ++i) {
        int expected = 0;
        if (slotState[i].compare_exchange_strong(expected, 1)) {
            std::memcpy(slotPath[i], temporary.c_str(), temporary.size() + 1);
            slotState[i].store(2);
            slot_ = i;
            return;
        }
    }
}

TemporaryFileGuard::~TemporaryFileGuard() {
    if (slot_ >= 0) slotState[slot_].store(0);
}

void removeTemporariesOnSignal() {
    for (int sig : {SIGTERM, SIGINT, SIGHUP, SIGXCPU}) {
        struct sigaction sa {};
        sa.sa_handler = onSignal;
        sigemptyset(&sa.sa_mask);
        sigaction(sig, &sa, nullptr);
    }
}

bool replaceFile(const std::string& path, const std::function<bool(std::ostream&)>& write,
                 std::string* error) {
    const std::string temp = temporaryName(path);
    const TemporaryFileGuard guard(temp);
    std::error_code ec;
    {
        std::ofstream out(temp, std::ios::binary | std::ios::trunc);
        if (!out) {
            if (error) *error = "cannot write " + temp;
            return false;
        }
        if (!write(out) || !out.flush()) {
            if (error) *error = "writing " + temp + " failed";
            out.close();
            std::filesystem::remove(temp, ec);
            return false;
        }
    }
    std::filesystem::rename(temp, path, ec);
    if (ec) {
        if (error) *error = "cannot rename " + temp + " to " + path + ": " + ec.message();
        std::filesystem::remove(temp, ec);
        return false;
    }
    return true;
}

}  // namespace reyes
