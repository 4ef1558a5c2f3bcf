// Procedural primitives (RISpec 3.2 §5.7): DelayedReadArchive, RunProgram and DynamicLoad
// expand when the renderer first reaches their bound, and what they make is rendered like the
// scene's own primitives. RunProgram speaks the RISpec pipe protocol with one long-lived child
// per program; DynamicLoad plug-ins are shared objects calling the C binding (ribparse/c/ri.h).
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "reyes/frame.h"
#include "reyes/math.h"
#include "ribparse/ri.h"

namespace reyes {

class RibParser;
class SceneBuilder;
class ProceduralProgram;

struct ProceduralCall {
    /// "DelayedReadArchive", "RunProgram", "DynamicLoad", or a plug-in's own (`function`)
    std::string kind;
    std::vector<std::string> args;  ///< archive / program command line / plug-in, and its data
    std::shared_ptr<ProceduralFunction> function;  ///< a plug-in's RiProcedural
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
    struct Plugin;
    const Plugin* plugin(const std::string& name, const SourceLoc& loc);
    /// `name` as given if it has a folder, else the first of the procedural search path, the
    /// RIB file's folder and the plug-ins shipped with reyes that holds a file `name` (or
    /// `name` + each of `suffixes`); empty if none does.
    std::string find(const std::string& name, const SourceLoc& loc,
                     const std::vector<std::string>& suffixes) const;

    const SceneBuilder& world_;
    Diagnostics& diag_;
    RibParser* parser_ = nullptr;
    std::mutex mutex_;
    std::vector<std::pair<std::string, std::unique_ptr<ProceduralProgram>>> programs_;
    std::vector<std::pair<std::string, std::unique_ptr<Plugin>>> plugins_;
};

std::shared_ptr<PrimitiveFactory> makeProcedural(std::shared_ptr<ProceduralHost> host,
                                                 ProceduralCall call);

}  // namespace reyes
