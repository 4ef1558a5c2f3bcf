// Every geometric request the renderer makes primitives of: its name, its arguments' names
// (RISpec 3.2's, in the order of the request), and its builder.
#include <algorithm>

#include "reyes/geometry/geometry.h"

namespace reyes {

const std::vector<GeometryType>& geometryTypes() {
    static const std::vector<GeometryType> table = {
        {"Sphere", {"radius", "zmin", "zmax", "thetamax"}, buildQuadric},
        {"Cone", {"height", "radius", "thetamax"}, buildQuadric},
        {"Cylinder", {"radius", "zmin", "zmax", "thetamax"}, buildQuadric},
        {"Hyperboloid", {"x1", "y1", "z1", "x2", "y2", "z2", "thetamax"}, buildQuadric},
        {"Paraboloid", {"rmax", "zmin", "zmax", "thetamax"}, buildQuadric},
        {"Disk", {"height", "radius", "thetamax"}, buildQuadric},
        {"Torus", {"majorradius", "minorradius", "phimin", "phimax", "thetamax"}, buildQuadric},
        {"Polygon", {}, buildPolygons},
        {"GeneralPolygon", {"nvertices"}, buildPolygons},
        {"PointsPolygons", {"nvertices", "vertices"}, buildPolygons},
        {"PointsGeneralPolygons", {"nloops", "nvertices", "vertices"}, buildPolygons},
        {"Patch", {"type"}, buildPatchMesh},
        {"PatchMesh", {"type", "nu", "uwrap", "nv", "vwrap"}, buildPatchMesh},
        {"NuPatch",
         {"nu", "uorder", "uknot", "umin", "umax", "nv", "vorder", "vknot", "vmin", "vmax"},
         buildNuPatch},
        {"SubdivisionMesh",
         {"scheme", "nvertices", "vertices", "tags", "nargs", "intargs", "floatargs"},
         buildSubdivisionMesh},
        {"HierarchicalSubdivisionMesh",
         {"scheme", "nvertices", "vertices", "tags", "nargs", "intargs", "floatargs", "stringargs"},
         buildSubdivisionMesh},
        {"Curves", {"type", "nvertices", "wrap"}, buildCurves},
        {"Points", {}, buildPoints},
        {"Blobby", {"nleaf", "code", "floats", "strings"}, buildBlobby},
    };
    return table;
}

const GeometryType* findGeometry(const std::string& name) {
    const auto& table = geometryTypes();
    auto it = std::find_if(table.begin(), table.end(),
                           [&](const GeometryType& t) { return name == t.name; });
    return it == table.end() ? nullptr : &*it;
}

const Arg& GeometrySamples::arg(const char* name, size_t k) const {
    static const Arg none;
    const Request& r = samples_[k];
    for (size_t i = 0; i < type_.args.size() && i < r.args.size(); ++i)
        if (std::string_view(type_.args[i]) == name) return r.args[i];
    return none;
}

std::vector<Vec3> positionsOf(const ParamList& params) {
    std::vector<Vec3> P;
    if (const Param* p = params.find("P")) {
        for (size_t i = 0; i + 2 < p->floats.size(); i += 3)
            P.emplace_back(p->floats[i], p->floats[i + 1], p->floats[i + 2]);
    } else if (const Param* pw = params.find("Pw")) {
        for (size_t i = 0; i + 3 < pw->floats.size(); i += 4) {
            float w = pw->floats[i + 3] != 0 ? pw->floats[i + 3] : 1.0f;
            P.emplace_back(pw->floats[i] / w, pw->floats[i + 1] / w, pw->floats[i + 2] / w);
        }
    }
    return P;
}

std::vector<std::vector<Vec3>> GeometrySamples::positions() const {
    std::vector<std::vector<Vec3>> P;
    for (const Request& r : samples_) P.push_back(positionsOf(r.params));
    return P;
}

}  // namespace reyes
