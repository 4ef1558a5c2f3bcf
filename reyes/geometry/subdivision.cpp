// SubdivisionMesh and HierarchicalSubdivisionMesh (RISpec 3.2 §5.5, PRMan's extension): the
// mesh and its tags, every sample's positions a key.
#include "reyes/geometry/geometry.h"
#include "reyes/primvars.h"
#include "reyes/subdiv.h"

namespace reyes {

void buildSubdivisionMesh(GeometrySink& sink, const GeometrySamples& samples) {
    const Request& first = samples.first();
    SubdivInput in;
    in.scheme = samples.arg("scheme").s;
    in.nverts = samples.arg("nvertices").ints;
    in.verts = samples.arg("vertices").ints;
    in.tags = samples.arg("tags").strings;
    in.nargs = samples.arg("nargs").ints;
    in.intargs = samples.arg("intargs").ints;
    in.floatargs = samples.arg("floatargs").floats;
    in.hierarchical = samples.name() == "HierarchicalSubdivisionMesh";
    if (in.hierarchical) in.stringargs = samples.arg("stringargs").strings;
    in.P = samples.positions();
    in.keyTimes = samples.times();
    in.primvars = std::make_shared<Primvars>(first.params, sink.colorSamples());
    sink.setLocation(first.loc);
    std::vector<std::string> warnings;
    auto factory =
        makeSubdivisionMesh(std::move(in), &sink.diagnostics(), sink.location(), warnings);
    for (const std::string& w : warnings) sink.warnOnce(w);
    sink.add(std::move(factory));
}

}  // namespace reyes
