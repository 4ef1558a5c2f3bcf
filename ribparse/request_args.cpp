#include "ribparse/request_args.h"

#include <map>

namespace reyes {

const std::vector<std::string_view>* argumentNames(std::string_view request) {
    static const std::map<std::string_view, std::vector<std::string_view>> names = {
        {"Sphere", {"radius", "zmin", "zmax", "thetamax"}},
        {"Cone", {"height", "radius", "thetamax"}},
        {"Cylinder", {"radius", "zmin", "zmax", "thetamax"}},
        {"Hyperboloid", {"x1", "y1", "z1", "x2", "y2", "z2", "thetamax"}},
        {"Paraboloid", {"rmax", "zmin", "zmax", "thetamax"}},
        {"Disk", {"height", "radius", "thetamax"}},
        {"Torus", {"majorradius", "minorradius", "phimin", "phimax", "thetamax"}},
        {"Polygon", {}},
        {"GeneralPolygon", {"nvertices"}},
        {"PointsPolygons", {"nvertices", "vertices"}},
        {"PointsGeneralPolygons", {"nloops", "nvertices", "vertices"}},
        {"Patch", {"type"}},
        {"PatchMesh", {"type", "nu", "uwrap", "nv", "vwrap"}},
        {"NuPatch",
         {"nu", "uorder", "uknot", "umin", "umax", "nv", "vorder", "vknot", "vmin", "vmax"}},
        {"TrimCurve", {"ncurves", "order", "knot", "min", "max", "n", "u", "v", "w"}},
        {"SubdivisionMesh",
         {"scheme", "nvertices", "vertices", "tags", "nargs", "intargs", "floatargs"}},
        {"HierarchicalSubdivisionMesh",
         {"scheme", "nvertices", "vertices", "tags", "nargs", "intargs", "floatargs",
          "stringargs"}},
        {"Curves", {"type", "nvertices", "wrap"}},
        {"Points", {}},
        {"Blobby", {"nleaf", "code", "floats", "strings"}},
    };
    auto it = names.find(request);
    return it == names.end() ? nullptr : &it->second;
}

const Arg& argument(const Request& r, std::string_view name) {
    static const Arg none;
    const std::vector<std::string_view>* names = argumentNames(r.name);
    if (!names) return none;
    for (size_t i = 0; i < names->size() && i < r.args.size(); ++i)
        if ((*names)[i] == name) return r.args[i];
    return none;
}

}  // namespace reyes
