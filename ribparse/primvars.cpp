#include "primvars.h"

#include <algorithm>
#include <set>
#include <string_view>

#include "ribparse/request_args.h"

namespace reyes {

int64_t PrimvarCounts::forClass(StorageClass c) const {
    switch (c) {
        case StorageClass::Constant: return 1;
        case StorageClass::Uniform: return uniform;
        case StorageClass::Varying: return varying;
        case StorageClass::Vertex: return vertex;
        case StorageClass::FaceVarying:
        case StorageClass::FaceVertex: return faceVarying;
    }
    return 1;
}

PrimitiveCheck primitiveKind(const std::string& n) {
    static const std::set<std::string, std::less<>> checked = {
        "Polygon", "GeneralPolygon", "PointsPolygons", "PointsGeneralPolygons", "Patch",
        "PatchMesh", "NuPatch", "SubdivisionMesh", "HierarchicalSubdivisionMesh", "Sphere",
        "Cone", "Cylinder", "Hyperboloid", "Paraboloid", "Disk", "Torus", "Points", "Curves",
        "Blobby"};
    if (checked.count(n)) return PrimitiveCheck::Checked;
    if (n == "Geometry" || n == "Procedural" || n == "ObjectInstance")
        return PrimitiveCheck::Unchecked;
    return PrimitiveCheck::NotPrimitive;
}

namespace {

int64_t sum(const std::vector<int>& v) {
    int64_t s = 0;
    for (int x : v) s += x;
    return s;
}

// Number of positions given by P (3 per point) or Pw (4 per point); -1 when neither is there
// or the count is not a whole number of points (the reason is then in `error`).
int64_t positionCount(const Request& r, std::string& error, bool allowPz = false) {
    if (const Param* p = r.params.find("P")) {
        if (p->floats.size() % 3) {
            error = strprintf("\"P\" has %zu values, not a multiple of 3", p->floats.size());
            return -1;
        }
        return int64_t(p->floats.size() / 3);
    }
    if (const Param* p = r.params.find("Pw")) {
        if (p->floats.size() % 4) {
            error = strprintf("\"Pw\" has %zu values, not a multiple of 4", p->floats.size());
            return -1;
        }
        return int64_t(p->floats.size() / 4);
    }
    if (allowPz) {
        if (const Param* p = r.params.find("Pz")) return int64_t(p->floats.size());
    }
    error = allowPz ? "needs \"P\", \"Pw\" or \"Pz\"" : "needs \"P\" or \"Pw\"";
    return -1;
}

bool checkIndices(const std::vector<int>& verts, int64_t& vertexCount, std::string& error) {
    int maxIndex = -1;
    for (int v : verts) {
        if (v < 0) {
            error = strprintf("vertex index %d is negative", v);
            return false;
        }
        maxIndex = std::max(maxIndex, v);
    }
    vertexCount = int64_t(maxIndex) + 1;
    return true;
}

bool checkFaceSizes(const std::vector<int>& nverts, int minimum, const char* what,
                    std::string& error) {
    for (size_t i = 0; i < nverts.size(); ++i) {
        if (nverts[i] < minimum) {
            error = strprintf("%s %zu has %d vertices; at least %d are needed", what, i,
                              nverts[i], minimum);
            return false;
        }
    }
    return true;
}

bool wrapMode(const std::string& w, bool& periodic, std::string& error) {
    if (w == "periodic") periodic = true;
    else if (w == "nonperiodic") periodic = false;
    else {
        error = "wrap mode '" + w + "' is neither \"periodic\" nor \"nonperiodic\"";
        return false;
    }
    return true;
}

// Patches along one direction of a bicubic patch mesh or curve with `n` control points.
bool cubicSegments(int64_t n, int step, bool periodic, int64_t& segments, const char* what,
                   std::string& error) {
    if (periodic) {
        if (n < 1 || n % step) {
            error = strprintf("periodic %s needs a multiple of %d control points, not %lld", what,
                              step, (long long)n);
            return false;
        }
        segments = n / step;
    } else {
        if (n < 4 || (n - 4) % step) {
            error = strprintf("%s needs 4 + k*%d control points, not %lld", what, step,
                              (long long)n);
            return false;
        }
        segments = (n - 4) / step + 1;
    }
    return true;
}

bool checkKnots(const std::vector<float>& knots, int n, int order, float tmin, float tmax,
                char dir, std::string& error) {
    if (order < 1) {
        error = strprintf("%corder %d is less than 1", dir, order);
        return false;
    }
    if (n < order) {
        error = strprintf("n%c %d is less than %corder %d", dir, n, dir, order);
        return false;
    }
    if (int64_t(knots.size()) != int64_t(n) + order) {
        error = strprintf("%cknot has %zu values; n%c + %corder = %lld", dir, knots.size(), dir,
                          dir, (long long)n + order);
        return false;
    }
    for (size_t i = 1; i < knots.size(); ++i) {
        if (knots[i] < knots[i - 1]) {
            error = strprintf("%cknot decreases at %zu", dir, i);
            return false;
        }
    }
    if (!(tmin < tmax) || tmin < knots[size_t(order - 1)] || tmax > knots[size_t(n)]) {
        error = strprintf("%cmin %g and %cmax %g are not an interval within the knots [%g, %g]",
                          dir, tmin, dir, tmax, knots[size_t(order - 1)], knots[size_t(n)]);
        return false;
    }
    return true;
}

// Tags of SubdivisionMesh: the argument counts each tag takes. Unknown tags pass (the
// renderer warns that it ignores them).
bool checkSubdivTags(const Request& r, bool hierarchical, int64_t vertexCount,
                     std::string& error) {
    const auto& tags = argument(r, "tags").strings;
    const auto& nargs = argument(r, "nargs").ints;
    const auto& intargs = argument(r, "intargs").ints;
    const auto& floatargs = argument(r, "floatargs").floats;
    size_t per = hierarchical ? 3 : 2;
    if (nargs.size() != per * tags.size()) {
        error = strprintf("nargs has %zu values; %zu tags need %zu", nargs.size(), tags.size(),
                          per * tags.size());
        return false;
    }
    int64_t ints = 0, floats = 0, strings = 0;
    for (size_t t = 0; t < tags.size(); ++t) {
        int ni = nargs[per * t], nf = nargs[per * t + 1];
        int ns = hierarchical ? nargs[per * t + 2] : 0;
        if (ni < 0 || nf < 0 || ns < 0) {
            error = strprintf("negative argument count for tag \"%s\"", tags[t].c_str());
            return false;
        }
        if (ints + ni > int64_t(intargs.size()) || floats + nf > int64_t(floatargs.size())) {
            ints += ni;  // too few arguments: the totals below report it
            floats += nf;
            strings += ns;
            continue;
        }
        const std::string& tag = tags[t];
        bool vertexArgs = tag == "crease" || tag == "corner";
        if (vertexArgs) {
            for (int k = 0; k < ni; ++k) {
                int v = intargs[size_t(ints + k)];
                if (v < 0 || v >= vertexCount) {
                    error = strprintf("tag \"%s\" names vertex %d; the mesh has %lld", tag.c_str(),
                                      v, (long long)vertexCount);
                    return false;
                }
            }
        }
        if (tag == "crease" && (ni < 2 || (nf != 1 && nf != ni - 1))) {
            error = "tag \"crease\" needs 2 or more vertices and 1 or (n-1) sharpness values";
            return false;
        }
        if (tag == "corner" && (nf != 1 && nf != ni)) {
            error = "tag \"corner\" needs 1 or n sharpness values";
            return false;
        }
        // (Floats after the mode are accepted and unused: MayaMan writes [1 0] [0].)
        if ((tag == "interpolateboundary" || tag == "facevaryinginterpolateboundary") && ni > 1) {
            error = strprintf("tag \"%s\" takes at most one integer", tag.c_str());
            return false;
        }
        ints += ni;
        floats += nf;
        strings += ns;
    }
    if (ints != int64_t(intargs.size())) {
        error = strprintf("intargs has %zu values; the tags need %lld", intargs.size(),
                          (long long)ints);
        return false;
    }
    if (floats != int64_t(floatargs.size())) {
        error = strprintf("floatargs has %zu values; the tags need %lld", floatargs.size(),
                          (long long)floats);
        return false;
    }
    if (hierarchical && strings != int64_t(r.args[7].strings.size())) {
        error = strprintf("stringargs has %zu values; the tags need %lld",
                          r.args[7].strings.size(), (long long)strings);
        return false;
    }
    return true;
}

// Walks Blobby's program (RISpec 3.2 §5.x, Pixar AppNote 31): leaf opcodes 1000-1004 read
// the floats and strings arrays; operators 0-7 combine earlier results, which are numbered
// in order of appearance.
bool checkBlobbyCode(const Request& r, std::string& error) {
    const auto& code = argument(r, "code").ints;
    int64_t nfloats = int64_t(argument(r, "floats").floats.size());
    int64_t nstrings = int64_t(argument(r, "strings").strings.size());
    int nleaf = argument(r, "nleaf").i;
    int64_t results = 0, fields = 0, leaves = 0;
    size_t i = 0;
    auto operand = [&](size_t k, int64_t& v) {
        if (i + k >= code.size()) {
            error = strprintf("opcode %d at %zu is missing operands", code[i], i);
            return false;
        }
        v = code[i + k];
        return true;
    };
    auto floatsAt = [&](int64_t at, int64_t count) {
        if (at < 0 || count < 0 || at + count > nfloats) {
            error = strprintf("opcode %d at %zu reads floats %lld..%lld of %lld", code[i], i,
                              (long long)at, (long long)(at + count - 1), (long long)nfloats);
            return false;
        }
        return true;
    };
    auto stringAt = [&](int64_t at) {
        if (at < 0 || at >= nstrings) {
            error = strprintf("opcode %d at %zu reads string %lld of %lld", code[i], i,
                              (long long)at, (long long)nstrings);
            return false;
        }
        return true;
    };
    auto result = [&](int64_t index) {
        if (index < 0 || index >= results) {
            error = strprintf("opcode %d at %zu uses result %lld; only %lld exist", code[i], i,
                              (long long)index, (long long)results);
            return false;
        }
        return true;
    };
    while (i < code.size()) {
        int op = code[i];
        int64_t x, y, z, w, v;
        size_t length;
        switch (op) {
            case 1000:
            case 1001:
            case 1002:
                if (!operand(1, x) || !floatsAt(x, op == 1000 ? 1 : op == 1001 ? 16 : 23))
                    return false;
                length = 2;
                ++leaves;
                fields += op != 1000;
                break;
            case 1003:
                if (!operand(1, x) || !operand(2, y) || !stringAt(x) || !floatsAt(y, 4))
                    return false;
                length = 3;
                ++leaves;
                ++fields;
                break;
            case 1004:
                if (!operand(1, x) || !operand(2, y) || !operand(3, z) || !operand(4, w) ||
                    !operand(5, v) || !stringAt(x) || !floatsAt(z, y) ||
                    (w > 0 && (!stringAt(v) || !stringAt(v + w - 1))))
                    return false;
                length = 6;
                ++leaves;
                ++fields;
                break;
            case 9000:
                // AIR's dynamic blob op: a count, then the plug-in's name, its transformation
                // and what else the plug-in takes. Renderers without AIR's plug-ins leave it
                // out (as Aqsis does).
                if (!operand(1, x)) return false;
                if (x < 2 || i + 2 + size_t(x) > code.size()) {
                    error = strprintf("opcode %d at %zu has %lld operands", op, i, (long long)x);
                    return false;
                }
                if (!operand(2, y) || !operand(3, z) || !stringAt(y) || !floatsAt(z, 16)) return false;
                length = 2 + size_t(x);
                ++leaves;  // like a constant, it may or may not count in nleaf
                break;
            case 0:
            case 1:
            case 2:
            case 3: {
                if (!operand(1, x)) return false;
                if (x < 1 || i + 2 + size_t(x) > code.size()) {
                    error = strprintf("opcode %d at %zu has %lld operands", op, i, (long long)x);
                    return false;
                }
                for (int64_t k = 0; k < x; ++k)
                    if (!result(code[i + 2 + size_t(k)])) return false;
                length = 2 + size_t(x);
                break;
            }
            case 4:
            case 5:
                if (!operand(1, x) || !operand(2, y) || !result(x) || !result(y)) return false;
                length = 3;
                break;
            case 6:
            case 7:
                if (!operand(1, x) || !result(x)) return false;
                length = 2;
                break;
            default:
                error = strprintf("unknown opcode %d at %zu", op, i);
                return false;
        }
        ++results;
        i += length;
    }
    // Constants may or may not count as leaves; the fields always do.
    if (nleaf < fields || nleaf > leaves) {
        error = strprintf("nleaf is %d but the code has %lld primitive fields", nleaf,
                          (long long)fields);
        return false;
    }
    return true;
}

}  // namespace

bool primitiveCounts(const Request& r, int ustep, int vstep, PrimvarCounts& c,
                     std::string& error) {
    const std::string& n = r.name;
    auto a = [&r](std::string_view name) -> const Arg& { return argument(r, name); };
    c = PrimvarCounts{};
    if (n == "Polygon" || n == "Points") {
        int64_t np = positionCount(r, error);
        if (np < 0) return false;
        if (n == "Polygon" && np < 3) {
            error = strprintf("has %lld vertices; at least 3 are needed", (long long)np);
            return false;
        }
        c.varying = c.vertex = c.faceVarying = np;
        return true;
    }
    if (n == "GeneralPolygon") {
        const auto& nvertices = a("nvertices").ints;
        if (nvertices.empty()) {
            error = "has no loops";
            return false;
        }
        if (!checkFaceSizes(nvertices, 3, "loop", error)) return false;
        int64_t total = sum(nvertices);
        int64_t np = positionCount(r, error);
        if (np < 0) return false;
        if (np != total) {
            error = strprintf("\"P\" has %lld points; nverts adds up to %lld", (long long)np,
                              (long long)total);
            return false;
        }
        c.varying = c.vertex = c.faceVarying = total;
        return true;
    }
    if (n == "PointsPolygons" || n == "PointsGeneralPolygons" || n == "SubdivisionMesh" ||
        n == "HierarchicalSubdivisionMesh") {
        bool general = n == "PointsGeneralPolygons";
        bool subdiv = !general && n != "PointsPolygons";
        const auto& nverts = a("nvertices").ints;
        const auto& verts = a("vertices").ints;
        const auto& nloops = a("nloops").ints;
        const std::string& scheme = a("scheme").s;
        int64_t faces = int64_t(general ? nloops.size() : nverts.size());
        if (general) {
            for (size_t i = 0; i < nloops.size(); ++i) {
                if (nloops[i] < 1) {
                    error = strprintf("polygon %zu has %d loops", i, nloops[i]);
                    return false;
                }
            }
            if (sum(nloops) != int64_t(nverts.size())) {
                error = strprintf("nverts has %zu values; nloops adds up to %lld", nverts.size(),
                                  (long long)sum(nloops));
                return false;
            }
        }
        if (!checkFaceSizes(nverts, 3, general ? "loop" : "face", error)) return false;
        if (subdiv && scheme != "catmull-clark" && scheme != "loop" && scheme != "bilinear") {
            error = "unknown subdivision scheme \"" + scheme + "\"";
            return false;
        }
        if (subdiv && scheme == "loop") {
            for (size_t i = 0; i < nverts.size(); ++i) {
                if (nverts[i] != 3) {
                    error = strprintf("the loop scheme needs triangles; face %zu has %d vertices",
                                      i, nverts[i]);
                    return false;
                }
            }
        }
        int64_t total = sum(nverts);
        if (total != int64_t(verts.size())) {
            error = strprintf("verts has %zu values; nverts adds up to %lld", verts.size(),
                              (long long)total);
            return false;
        }
        int64_t vertexCount;
        if (!checkIndices(verts, vertexCount, error)) return false;
        if (subdiv && !checkSubdivTags(r, n == "HierarchicalSubdivisionMesh", vertexCount, error))
            return false;
        int64_t np = positionCount(r, error);
        if (np < 0) return false;
        if (np < vertexCount) {
            error = strprintf("\"P\" has %lld points; the faces use %lld", (long long)np,
                              (long long)vertexCount);
            return false;
        }
        // Points the faces do not use are legal; P gives the vertex count.
        c.uniform = faces;
        c.varying = c.vertex = np;
        c.faceVarying = total;
        return true;
    }
    if (n == "Patch") {
        const std::string& type = a("type").s;
        if (type != "bilinear" && type != "bicubic") {
            error = "patch type \"" + type + "\" is neither \"bilinear\" nor \"bicubic\"";
            return false;
        }
        c.varying = c.faceVarying = 4;
        c.vertex = type == "bilinear" ? 4 : 16;
        int64_t np = positionCount(r, error, true);
        if (np < 0) return false;
        if (np != c.vertex) {
            error = strprintf("%s patch needs %lld control points, not %lld", type.c_str(),
                              (long long)c.vertex, (long long)np);
            return false;
        }
        return true;
    }
    if (n == "PatchMesh") {
        const std::string& type = a("type").s;
        int64_t nu = a("nu").i, nv = a("nv").i;
        bool uper, vper;
        if (!wrapMode(a("uwrap").s, uper, error) || !wrapMode(a("vwrap").s, vper, error))
            return false;
        int64_t nup, nvp;
        if (type == "bilinear") {
            int64_t minimum = 2;
            if (nu < minimum || nv < minimum) {
                error = strprintf("bilinear patch mesh needs nu, nv >= 2, not %lld x %lld",
                                  (long long)nu, (long long)nv);
                return false;
            }
            nup = uper ? nu : nu - 1;
            nvp = vper ? nv : nv - 1;
            c.varying = nu * nv;
        } else if (type == "bicubic") {
            if (!cubicSegments(nu, ustep, uper, nup, "u direction", error) ||
                !cubicSegments(nv, vstep, vper, nvp, "v direction", error))
                return false;
            c.varying = (nup + (uper ? 0 : 1)) * (nvp + (vper ? 0 : 1));
        } else {
            error = "patch type \"" + type + "\" is neither \"bilinear\" nor \"bicubic\"";
            return false;
        }
        c.uniform = nup * nvp;
        c.vertex = nu * nv;
        c.faceVarying = c.varying;
        int64_t np = positionCount(r, error, true);
        if (np < 0) return false;
        if (np != c.vertex) {
            error = strprintf("\"P\" has %lld points; nu x nv = %lld", (long long)np,
                              (long long)c.vertex);
            return false;
        }
        return true;
    }
    if (n == "NuPatch") {
        int nu = a("nu").i, uorder = a("uorder").i, nv = a("nv").i, vorder = a("vorder").i;
        if (!checkKnots(a("uknot").floats, nu, uorder, a("umin").f, a("umax").f, 'u', error) ||
            !checkKnots(a("vknot").floats, nv, vorder, a("vmin").f, a("vmax").f, 'v', error))
            return false;
        c.vertex = int64_t(nu) * nv;
        c.uniform = int64_t(nu - uorder + 1) * (nv - vorder + 1);
        c.varying = c.faceVarying = int64_t(nu - uorder + 2) * (nv - vorder + 2);
        int64_t np = positionCount(r, error);
        if (np < 0) return false;
        if (np != c.vertex) {
            error = strprintf("has %lld control points; nu x nv = %lld", (long long)np,
                              (long long)c.vertex);
            return false;
        }
        return true;
    }
    if (n == "Sphere" || n == "Cone" || n == "Cylinder" || n == "Hyperboloid" ||
        n == "Paraboloid" || n == "Disk" || n == "Torus") {
        c.varying = c.vertex = c.faceVarying = 4;
        return true;
    }
    if (n == "Curves") {
        const std::string& type = a("type").s;
        const auto& nvertices = a("nvertices").ints;
        bool periodic;
        if (!wrapMode(a("wrap").s, periodic, error)) return false;
        if (type != "linear" && type != "cubic") {
            error = "curve type \"" + type + "\" is neither \"linear\" nor \"cubic\"";
            return false;
        }
        int64_t varying = 0;
        for (size_t i = 0; i < nvertices.size(); ++i) {
            int64_t nvi = nvertices[i];
            if (type == "linear") {
                if (nvi < 2) {
                    error = strprintf("curve %zu has %lld vertices; at least 2 are needed", i,
                                      (long long)nvi);
                    return false;
                }
                varying += nvi;
            } else {
                int64_t segments;
                if (!cubicSegments(nvi, vstep, periodic, segments, "cubic curve", error)) {
                    error = strprintf("curve %zu: ", i) + error;
                    return false;
                }
                varying += segments + (periodic ? 0 : 1);
            }
        }
        c.uniform = int64_t(nvertices.size());
        c.vertex = sum(nvertices);
        c.varying = c.faceVarying = varying;
        int64_t np = positionCount(r, error);
        if (np < 0) return false;
        if (np != c.vertex) {
            error = strprintf("\"P\" has %lld points; nvertices adds up to %lld", (long long)np,
                              (long long)c.vertex);
            return false;
        }
        return true;
    }
    if (n == "Blobby") {
        if (!checkBlobbyCode(r, error)) return false;
        c.varying = c.vertex = c.faceVarying = a("nleaf").i;
        return true;
    }
    return true;
}

bool checkTrimCurve(const Request& r, std::string& error) {
    auto a = [&r](std::string_view name) -> const Arg& { return argument(r, name); };
    const auto& ncurves = a("ncurves").ints;
    const auto& order = a("order").ints;
    const auto& n = a("n").ints;
    for (int k : ncurves) {
        if (k < 1) {
            error = "a trim loop has no curves";
            return false;
        }
    }
    int64_t curves = sum(ncurves);
    if (int64_t(order.size()) != curves || int64_t(n.size()) != curves ||
        int64_t(a("min").floats.size()) != curves || int64_t(a("max").floats.size()) != curves) {
        error = strprintf("order, min, max and n need %lld values (the sum of ncurves)",
                          (long long)curves);
        return false;
    }
    int64_t knots = 0, points = 0;
    for (size_t i = 0; i < order.size(); ++i) {
        if (order[i] < 1 || n[i] < order[i]) {
            error = strprintf("curve %zu has order %d and %d control points", i, order[i], n[i]);
            return false;
        }
        knots += int64_t(order[i]) + n[i];
        points += n[i];
    }
    if (int64_t(a("knot").floats.size()) != knots) {
        error = strprintf("knot has %zu values; the curves need %lld", a("knot").floats.size(),
                          (long long)knots);
        return false;
    }
    if (int64_t(a("u").floats.size()) != points || int64_t(a("v").floats.size()) != points ||
        int64_t(a("w").floats.size()) != points) {
        error = strprintf("u, v and w need %lld values each", (long long)points);
        return false;
    }
    return true;
}

}  // namespace reyes
