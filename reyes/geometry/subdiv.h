// Subdivision surfaces (RISpec 3.2 SubdivisionMesh, PRMan HierarchicalSubdivisionMesh) through
// OpenSubdiv: Catmull-Clark, Loop and bilinear schemes; creases, corners, holes,
// interpolateboundary, facevarying interpolation. The limit surface is evaluated exactly from
// OpenSubdiv's patch table (B-spline patches, Gregory end caps), one face per ptex face.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "reyes/geometry/meshpatch.h"

namespace reyes {

struct SubdivInput {
    std::string scheme;  ///< "catmull-clark", "loop", "bilinear"
    std::vector<int> nverts, verts;
    std::vector<std::string> tags;
    std::vector<int> nargs, intargs;
    std::vector<float> floatargs;
    std::vector<std::string> stringargs;
    bool hierarchical = false;         ///< nargs has 3 entries per tag (ints, floats, strings)
    std::vector<std::vector<Vec3>> P;  ///< per key
    std::vector<float> keyTimes{0.0f};
    std::shared_ptr<const Primvars> primvars;
};

/// The mesh's factory. OpenSubdiv's tables are built when the renderer first reaches the mesh;
/// a topology OpenSubdiv rejects is reported then, to `diag` at `loc`. `warnings` gets the
/// tags that are not supported.
std::shared_ptr<PrimitiveFactory> makeSubdivisionMesh(SubdivInput input, Diagnostics* diag,
                                                      SourceLoc loc,
                                                      std::vector<std::string>& warnings);

}  // namespace reyes
