#include "reyes/procedural_program.h"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

extern char** environ;

namespace reyes {

namespace {

// Writes everything; a program that has gone gives EPIPE, never a SIGPIPE death (the signal
// is held back on this thread and taken off again).
bool writeAll(int fd, const std::string& s) {
    sigset_t pipeSignal, old;
    sigemptyset(&pipeSignal);
    sigaddset(&pipeSignal, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipeSignal, &old);
    size_t done = 0;
    bool ok = true;
    while (done < s.size()) {
        ssize_t n = ::write(fd, s.data() + done, s.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            ok = false;
            break;
        }
        done += size_t(n);
    }
    int saved = errno;
    if (!ok && saved == EPIPE) {
        timespec zero{};
        while (sigtimedwait(&pipeSignal, nullptr, &zero) < 0 && errno == EINTR) {
        }
    }
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
    errno = saved;
    return ok;
}

}  // namespace

/// One reply: the bytes up to (not including) the '\377' that ends it.
class ProgramReply : public ByteSource {
  public:
    explicit ProgramReply(ProceduralProgram& p) : program_(p) {}
    ~ProgramReply() override {
        if (!ended_) program_.markBroken();  // left unread: the pipe is out of step
    }
    size_t read(char* dst, size_t n) override {
        if (ended_ || n == 0) return 0;
        pollfd pfd{program_.fromChild_, POLLIN, 0};
        int ready;
        do ready = ::poll(&pfd, 1, ProceduralProgram::kReplyTimeoutSeconds * 1000);
        while (ready < 0 && errno == EINTR);
        if (ready == 0)
            return fail("no reply for " + std::to_string(ProceduralProgram::kReplyTimeoutSeconds) +
                        " s");
        ssize_t got;
        do got = ::read(program_.fromChild_, dst, n);
        while (got < 0 && errno == EINTR);
        if (got < 0) return fail(std::strerror(errno));
        if (got == 0) return fail("the program ended before its reply's closing '\\377' byte");
        raw_ += uint64_t(got);
        // The program writes nothing after the terminator until it is asked again.
        if (const void* end = std::memchr(dst, '\377', size_t(got))) {
            ended_ = true;
            return size_t(static_cast<const char*>(end) - dst);
        }
        return size_t(got);
    }
    uint64_t rawBytes() const override { return raw_; }

  private:
    size_t fail(std::string why) {
        error_ = std::move(why);
        ended_ = true;
        program_.markBroken();
        return 0;
    }
    ProceduralProgram& program_;
    bool ended_ = false;
    uint64_t raw_ = 0;
};

std::unique_ptr<ProceduralProgram> ProceduralProgram::start(const std::vector<std::string>& argv,
                                                            std::string& why) {
    if (argv.empty() || argv[0].empty()) {
        why = "no program named";
        return nullptr;
    }
    int in[2], out[2];
    if (::pipe2(in, O_CLOEXEC) != 0) {
        why = std::strerror(errno);
        return nullptr;
    }
    if (::pipe2(out, O_CLOEXEC) != 0) {
        why = std::strerror(errno);
        ::close(in[0]);
        ::close(in[1]);
        return nullptr;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, in[0], 0);
    posix_spawn_file_actions_adddup2(&actions, out[1], 1);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = -1;
    int rc = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(in[0]);
    ::close(out[1]);
    if (rc != 0) {
        why = std::strerror(rc);
        ::close(in[1]);
        ::close(out[0]);
        return nullptr;
    }
    std::unique_ptr<ProceduralProgram> p(new ProceduralProgram);
    p->pid_ = pid;
    p->toChild_ = in[1];
    p->fromChild_ = out[0];
    return p;
}

ProceduralProgram::~ProceduralProgram() {
    if (toChild_ >= 0) ::close(toChild_);
    if (fromChild_ >= 0) ::close(fromChild_);
    if (pid_ <= 0) return;
    // Its input is closed: a well-behaved program ends now. Give it a moment, then stop it.
    for (int i = 0; i < 200; ++i) {
        int status;
        pid_t r = ::waitpid(pid_, &status, WNOHANG);
        if (r == pid_ || (r < 0 && errno != EINTR)) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(pid_, SIGKILL);
    int status;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
}

std::unique_ptr<ByteSource> ProceduralProgram::request(float detail, const std::string& data,
                                                       std::string& why) {
    if (broken_) {
        why = "the program failed earlier";
        return nullptr;
    }
    char number[64];
    std::snprintf(number, sizeof number, "%g ", double(detail));
    if (!writeAll(toChild_, number + data + "\n")) {
        why = std::string("cannot write to the program: ") + std::strerror(errno);
        broken_ = true;
        return nullptr;
    }
    return std::make_unique<ProgramReply>(*this);
}

}  // namespace reyes
