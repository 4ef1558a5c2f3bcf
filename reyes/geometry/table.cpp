// Every geometric request the renderer makes primitives of, and its builder. The requests'
// arguments are read by the names ribparse gives them (ribparse/request_args.h), the ones the
// validator's counts use.
#include <algorithm>

#include "reyes/geometry/geometry.h"
#include "ribparse/request_args.h"

namespace reyes {

const std::vector<GeometryType>& geometryTypes() {
    static const std::vector<GeometryType> table = {
        {"Sphere", buildQuadric},
        {"Cone", buildQuadric},
        {"Cylinder", buildQuadric},
        {"Hyperboloid", buildQuadric},
        {"Paraboloid", buildQuadric},
        {"Disk", buildQuadric},
        {"Torus", buildQuadric},
        {"Polygon", buildPolygons},
        {"GeneralPolygon", buildPolygons},
        {"PointsPolygons", buildPolygons},
        {"PointsGeneralPolygons", buildPolygons},
        {"Patch", buildPatchMesh},
        {"PatchMesh", buildPatchMesh},
        {"NuPatch", buildNuPatch},
        {"SubdivisionMesh", buildSubdivisionMesh},
        {"HierarchicalSubdivisionMesh", buildSubdivisionMesh},
        {"Curves", buildCurves},
        {"Points", buildPoints},
        {"Blobby", buildBlobby},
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
    return argument(samples_[k], name);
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
