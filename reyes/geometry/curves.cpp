// Curves (RISpec 3.2 §5.6): linear and cubic curves in the current vertical Basis. Curves are
// hair unless their indirect visibility is set (book §3.2.4): unseen by indirectdiffuse()'s
// rays, reading the cache at their roots.
#include "reyes/curves.h"

#include "reyes/geometry/geometry.h"
#include "reyes/primvars.h"

namespace reyes {

namespace {

// Each hair's root and base normal for indirectdiffuse()'s "hairroot": given as "uniform point
// Proot" and "uniform normal Nroot", or the first vertex and the curve's N there (else its
// first segment's direction).
std::shared_ptr<Primvars> withRoots(std::shared_ptr<Primvars> primvars, const CurvesInput& in) {
    if (primvars->has("Proot") && primvars->has("Nroot")) return primvars;
    Primvars::Var proot, nroot;
    proot.name = "Proot";
    proot.decl.storage = StorageClass::Uniform;
    proot.decl.type = ParamType::Point;
    proot.size = 3;
    nroot = proot;
    nroot.name = "Nroot";
    nroot.decl.type = ParamType::Normal;
    const std::vector<Vec3>& P0 = in.P[0];
    size_t first = 0;
    for (int count : in.nvertices) {
        if (count <= 0 || first + size_t(count) > P0.size()) break;
        const Vec3 root = P0[first];
        Vec3 dir = first < in.N.size() ? in.N[first] : Vec3(0.0f);
        if (!(glm::dot(dir, dir) > 0) && count > 1) dir = P0[first + 1] - root;
        dir = glm::dot(dir, dir) > 0 ? glm::normalize(dir) : Vec3(0, 0, 1);
        proot.values.insert(proot.values.end(), {root.x, root.y, root.z});
        nroot.values.insert(nroot.values.end(), {dir.x, dir.y, dir.z});
        first += size_t(count);
    }
    auto out = std::make_shared<Primvars>(*primvars);
    if (!primvars->has("Proot")) out->vars.push_back(proot);
    if (!primvars->has("Nroot")) out->vars.push_back(nroot);
    return out;
}

}  // namespace

void buildCurves(GeometrySink& sink, const GeometrySamples& samples) {
    const ParamList& params = samples.first().params;
    auto floats = [&](const char* n) {
        const Param* p = params.find(n);
        return p && p->isFloat() ? p->floats : std::vector<float>();
    };
    sink.setLocation(samples.first().loc);
    const Attributes& attrs = sink.attributes();
    CurvesInput in;
    in.cubic = samples.arg("type").s == "cubic";
    in.nvertices = samples.arg("nvertices").ints;
    in.periodic = samples.arg("wrap").s == "periodic";
    in.vbasis = attrs.vbasis;
    in.vstep = attrs.vstep;
    in.P = samples.positions();
    in.keyTimes = samples.times();
    in.width = floats("width");
    in.constantWidth = params.getFloat("constantwidth", 1.0f);
    std::vector<float> n = floats("N");
    for (size_t i = 0; i + 2 < n.size(); i += 3) in.N.emplace_back(n[i], n[i + 1], n[i + 2]);
    in.primvars = withRoots(std::make_shared<Primvars>(params, sink.colorSamples()), in);
    // Hair unless the indirect visibility says otherwise.
    std::shared_ptr<Attributes> own;
    if (!attrs.indirectSet || !attrs.visibleToIndirect) {
        own = std::make_shared<Attributes>(attrs);
        if (!own->indirectSet) own->visibleToIndirect = false;
        if (!own->visibleToIndirect) own->hair = true;
    }
    sink.add(makeCurves(std::move(in)), own);
}

}  // namespace reyes
