// Process helpers for the farm: fork/exec with pipes and logs, quoting, atomic files.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "apps/farm/engine.h"

namespace farm {

const char* toString(TaskState s) {
    switch (s) {
        case TaskState::Pending:
            return "pending";
        case TaskState::Running:
            return "running";
        case TaskState::Succeeded:
            return "succeeded";
        case TaskState::Failed:
            return "failed";
        case TaskState::Cancelled:
            return "cancelled";
        case TaskState::Unknown:
            break;
    }
    return "unknown";
}

namespace {

std::vector<char*> argvOf(const std::vector<std::string>& argv) {
    std::vector<char*> a;
    for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    return a;
}

int waitStatus(pid_t pid) {
    int status = 0;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) return 127;
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
    return 127;
}

}  // namespace

int runCapture(const std::vector<std::string>& argv, std::string& out, bool mergeStderr) {
    out.clear();
    if (argv.empty()) return 127;
    int fds[2];
    if (pipe(fds) != 0) return 127;
    const pid_t pid = fork();
    if (pid < 0) {
        close(fds[0]);
        close(fds[1]);
        return 127;
    }
    if (pid == 0) {
        dup2(fds[1], 1);
        if (mergeStderr) dup2(fds[1], 2);
        close(fds[0]);
        close(fds[1]);
        auto a = argvOf(argv);
        execvp(a[0], a.data());
        _exit(127);
    }
    close(fds[1]);
    char buf[4096];
    ssize_t n;
    while ((n = read(fds[0], buf, sizeof buf)) != 0) {
        if (n < 0) {
            if (errno == EINTR) continue;
            break;
        }
        out.append(buf, size_t(n));
    }
    close(fds[0]);
    return waitStatus(pid);
}

int spawnLogged(const std::vector<std::string>& argv, const std::string& cwd,
                const std::string& log) {
    if (argv.empty()) return -1;
    const pid_t pid = fork();
    if (pid != 0) return pid;
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
        dup2(fd, 1);
        dup2(fd, 2);
        close(fd);
    }
    if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(127);
    auto a = argvOf(argv);
    execvp(a[0], a.data());
    std::fprintf(stderr, "cannot run %s: %s\n", a[0], std::strerror(errno));
    _exit(127);
}

int runLogged(const std::vector<std::string>& argv, const std::string& cwd,
              const std::string& log) {
    const int pid = spawnLogged(argv, cwd, log);
    return pid < 0 ? 127 : waitStatus(pid_t(pid));
}

std::string substituteTask(std::string text, const std::string& task) {
    for (size_t at; (at = text.find("{TASK}")) != std::string::npos;) text.replace(at, 6, task);
    return text;
}

std::vector<std::string> substituteTask(const std::vector<std::string>& argv, int index) {
    std::vector<std::string> out;
    for (const std::string& s : argv) out.push_back(substituteTask(s, std::to_string(index)));
    return out;
}

std::string shellQuote(const std::string& s) {
    bool plain = !s.empty();
    for (char c : s)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || std::strchr("/._-+=:,@%{}", c)))
            plain = false;
    if (plain) return s;
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

bool writeFileAtomically(const std::string& path, const std::string& text) {
    const std::string temp = path + ".tmp" + std::to_string(getpid());
    {
        std::ofstream f(temp, std::ios::binary | std::ios::trunc);
        if (!(f << text) || !f.flush()) {
            std::remove(temp.c_str());
            return false;
        }
    }
    if (std::rename(temp.c_str(), path.c_str()) != 0) {
        std::remove(temp.c_str());
        return false;
    }
    return true;
}

std::string readFile(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    std::ostringstream s;
    s << f.rdbuf();
    return s.str();
}

}  // namespace farm
