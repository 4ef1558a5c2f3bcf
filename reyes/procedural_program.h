// A RunProgram helper: a child process that answers "detail data\n" requests on its standard
// input with RIB on its standard output, each reply ended by a '\377' byte (RISpec 3.2 §5.7).
#pragma once

#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

#include "ribparse/source.h"

namespace reyes {

class ProceduralProgram {
  public:
    /// Starts `argv[0]` (a path, or a name looked up on $PATH) with the other arguments.
    /// Null, with `why`, if it cannot be started.
    static std::unique_ptr<ProceduralProgram> start(const std::vector<std::string>& argv,
                                                    std::string& why);
    /// Closes its input so it can end, and waits a little; then it is killed.
    ~ProceduralProgram();
    ProceduralProgram(const ProceduralProgram&) = delete;
    ProceduralProgram& operator=(const ProceduralProgram&) = delete;

    /// Sends one request; the reply is read, as it streams, from the source returned (read it
    /// to its end before the next request). Null, with `why`, if the program is gone.
    std::unique_ptr<ByteSource> request(float detail, const std::string& data, std::string& why);
    /// Set once a reply broke the protocol or the program died: it is not asked again.
    bool broken() const { return broken_; }
    void markBroken() { broken_ = true; }

    /// Seconds without a byte of reply after which the program is given up on.
    static constexpr int kReplyTimeoutSeconds = 300;

  private:
    ProceduralProgram() = default;
    friend class ProgramReply;
    pid_t pid_ = -1;
    int toChild_ = -1, fromChild_ = -1;
    bool broken_ = false;
};

}  // namespace reyes
