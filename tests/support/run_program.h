// Runs a program with arguments and standard input, capturing its output and exit status.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

namespace reyes::test {

struct ProgramResult {
    int status = -1;  ///< exit status, or -1 when killed by a signal
    int signal = 0;   ///< the signal that killed it, if any
    std::string out;
    std::string err;
};

/// Runs `argv[0]` with `argv`; feeds `input` on stdin. `closeStdoutAfter` > 0 closes the read
/// end of stdout after that many bytes (like `| head -c N`).
inline ProgramResult runProgram(const std::vector<std::string>& argv, const std::string& input = "",
                                size_t closeStdoutAfter = 0) {
    int in[2], out[2], err[2];
    if (pipe(in) || pipe(out) || pipe(err)) return {};
    pid_t pid = fork();
    if (pid == 0) {
        dup2(in[0], 0);
        dup2(out[1], 1);
        dup2(err[1], 2);
        for (int fd : {in[0], in[1], out[0], out[1], err[0], err[1]}) close(fd);
        std::vector<char*> args;
        for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
        args.push_back(nullptr);
        execv(args[0], args.data());
        _exit(127);
    }
    close(in[0]);
    close(out[1]);
    close(err[1]);
    ProgramResult r;
    size_t written = 0;
    bool inOpen = true, outOpen = true, errOpen = true;
    if (input.empty()) {
        close(in[1]);
        inOpen = false;
    }
    fcntl(in[1], F_SETFL, O_NONBLOCK);
    while (outOpen || errOpen) {
        pollfd fds[3];
        int n = 0;
        int outIndex = -1, errIndex = -1, inIndex = -1;
        if (outOpen) fds[outIndex = n++] = {out[0], POLLIN, 0};
        if (errOpen) fds[errIndex = n++] = {err[0], POLLIN, 0};
        if (inOpen) fds[inIndex = n++] = {in[1], POLLOUT, 0};
        if (poll(fds, nfds_t(n), 60000) <= 0) break;
        char buf[65536];
        if (outIndex >= 0 && fds[outIndex].revents) {
            ssize_t k = read(out[0], buf, sizeof buf);
            if (k > 0) r.out.append(buf, size_t(k));
            if (k <= 0 || (closeStdoutAfter && r.out.size() >= closeStdoutAfter)) {
                close(out[0]);
                outOpen = false;
            }
        }
        if (errIndex >= 0 && fds[errIndex].revents) {
            ssize_t k = read(err[0], buf, sizeof buf);
            if (k > 0)
                r.err.append(buf, size_t(k));
            else {
                close(err[0]);
                errOpen = false;
            }
        }
        if (inIndex >= 0 && fds[inIndex].revents) {
            ssize_t k = write(in[1], input.data() + written, input.size() - written);
            if (k > 0) written += size_t(k);
            if (k < 0 || written == input.size()) {
                close(in[1]);
                inOpen = false;
            }
        }
    }
    if (inOpen) close(in[1]);
    int status = 0;
    waitpid(pid, &status, 0);
    if (WIFEXITED(status)) r.status = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
    return r;
}

}  // namespace reyes::test
