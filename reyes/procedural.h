// Procedural primitives (RISpec 3.2 §5.7): DelayedReadArchive and RunProgram expand when the
// renderer first reaches their bound, and what they make is rendered like the scene's own
// primitives. RunProgram speaks the RISpec pipe protocol with one long-lived child per program.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "reyes/frame.h"
#include "reyes/math.h"

namespace reyes {

class RibParser;
class SceneBuilder;
class ProceduralProgram;

struct ProceduralCall {
    std::string kind;               ///< "DelayedReadArchive" or "RunProgram"
    std::vector<std::string> args;  ///< archive name / program command line and its data
    Bound3 bound;                   ///< object space
    SourceLoc loc;
};

/// Expands the procedurals of the frames one SceneBuilder makes. Expansions run one at a time:
/// they share the parser (inline archives, search paths) and the programs' pipes.
class ProceduralHost {
  public:
    ProceduralHost(const SceneBuilder& world, Diagnostics& diag);
    /// Ends the programs (closes their input and waits for them).
    ~ProceduralHost();
    void setParser(RibParser* parser) { parser_ = parser; }

    /// The primitives `call` makes, within `parent`; `detail` is the raster area of its bound.
    std::vector<FramePrimitive> expand(const ProceduralCall& call,
                                       const std::shared_ptr<ProceduralHost>& self,
                                       const PrimitiveContext& parent, float detail);

    /// Procedurals nested deeper than this are reported and left out (runaway recursion).
    static constexpr int kMaxDepth = 64;

  private:
    ProceduralProgram* program(const std::string& command, const SourceLoc& loc);

    const SceneBuilder& world_;
    Diagnostics& diag_;
    RibParser* parser_ = nullptr;
    std::mutex mutex_;
    std::vector<std::pair<std::string, std::unique_ptr<ProceduralProgram>>> programs_;
};

std::shared_ptr<PrimitiveFactory> makeProcedural(std::shared_ptr<ProceduralHost> host,
                                                 ProceduralCall call);

}  // namespace reyes
