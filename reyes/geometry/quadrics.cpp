// Sphere, Cone, Cylinder, Hyperboloid, Paraboloid, Disk, Torus (RISpec 3.2 §5.3).
#include "reyes/quadrics.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "reyes/geometry/geometry.h"
#include "reyes/patch.h"
#include "reyes/primvars.h"

namespace reyes {

namespace {

// A quadric: its (u, v) square cut into patches of at most 90 degrees of sweep (and two in v
// for spheres and tori), so that no patch edge is a closed curve or runs pole to pole; then
// even the coarsest dicing is a proper polyhedron. The cuts fall on exact fractions, so
// neighbouring patches share their edges bit for bit.
class QuadricFactory : public PrimitiveFactory {
  public:
    QuadricFactory(std::shared_ptr<const PatchSource> s, int nu, int nv)
        : source_(std::move(s)), nu_(nu), nv_(nv) {}
    void emit(std::vector<std::unique_ptr<reyes::Surface>>& out,
              const EmitContext&) const override {
        for (int j = 0; j < nv_; ++j)
            for (int i = 0; i < nu_; ++i)
                out.push_back(std::make_unique<Patch>(
                    source_,
                    PatchDomain::rectangle(float(i) / float(nu_), float(i + 1) / float(nu_),
                                           float(j) / float(nv_), float(j + 1) / float(nv_))));
    }

  private:
    std::shared_ptr<const PatchSource> source_;
    int nu_, nv_;
};

}  // namespace

void buildQuadric(GeometrySink& sink, const GeometrySamples& samples) {
    static const std::map<std::string, QuadricType> types = {
        {"Sphere", QuadricType::Sphere},
        {"Cone", QuadricType::Cone},
        {"Cylinder", QuadricType::Cylinder},
        {"Hyperboloid", QuadricType::Hyperboloid},
        {"Paraboloid", QuadricType::Paraboloid},
        {"Disk", QuadricType::Disk},
        {"Torus", QuadricType::Torus}};
    const QuadricType type = types.at(samples.name());
    sink.setLocation(samples.first().loc);
    // Every argument is a number; each sample's are a key of the motion.
    std::vector<QuadricParams> keys;
    for (const Request& r : samples.all()) {
        QuadricParams q;
        for (size_t i = 0; i < r.args.size() && i < 7; ++i) q.a[i] = r.args[i].f;
        keys.push_back(q);
    }
    float sweep = 360;
    int nv = 1;
    const auto& k0 = keys[0].a;
    switch (type) {
        case QuadricType::Sphere:
            sweep = k0[3];
            nv = 2;
            break;
        case QuadricType::Cone:
            sweep = k0[2];
            break;
        case QuadricType::Cylinder:
            sweep = k0[3];
            break;
        case QuadricType::Hyperboloid:
            sweep = k0[6];
            break;
        case QuadricType::Paraboloid:
            sweep = k0[3];
            break;
        case QuadricType::Disk:
            sweep = k0[2];
            break;
        case QuadricType::Torus:
            sweep = k0[4];
            nv = std::fabs(k0[3] - k0[2]) > 180 ? 4 : 2;
            break;
    }
    int nu = std::clamp(int(std::ceil(std::fabs(sweep) / 90.0f - 1e-4f)), 1, 4);
    auto source = makeQuadric(type, std::move(keys), samples.times());
    source->primvars = std::make_shared<Primvars>(samples.first().params, sink.colorSamples());
    sink.add(std::make_shared<QuadricFactory>(std::move(source), nu, nv));
}

}  // namespace reyes
