#include "reyes/geometry/quadrics.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "reyes/geometry/geometry.h"
#include "reyes/geometry/patch.h"
#include "reyes/primvars.h"

namespace reyes {

namespace {

struct Interval {
    float lo, hi;
};

Interval mul(Interval a, Interval b) {
    float p[4] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
    return {std::min(std::min(p[0], p[1]), std::min(p[2], p[3])),
            std::max(std::max(p[0], p[1]), std::max(p[2], p[3]))};
}

// The range of cos and sin over [a, b] radians.
void trigRange(float a, float b, Interval& c, Interval& s) {
    if (a > b) std::swap(a, b);
    c = {std::min(std::cos(a), std::cos(b)), std::max(std::cos(a), std::cos(b))};
    s = {std::min(std::sin(a), std::sin(b)), std::max(std::sin(a), std::sin(b))};
    // Extremes at multiples of pi/2 inside the range.
    const float half = 0.5f * kPi;
    for (float k = std::ceil(a / half); k * half <= b; k += 1) {
        int q = ((int(k) % 4) + 4) % 4;
        if (q == 0) c.hi = 1;
        if (q == 1) s.hi = 1;
        if (q == 2) c.lo = -1;
        if (q == 3) s.lo = -1;
    }
}

// cos and sin of the sweep angle u * thetamax, exact at the ends of a full circle so that the
// seam of a closed quadric evaluates identically from both sides.
void sweep(float u, float thetaMax, float& c, float& s) {
    bool full = std::fabs(std::fabs(thetaMax) - 2 * kPi) < 1e-6f;
    if (u == 0.0f || (full && u == 1.0f)) {
        c = 1;
        s = 0;
        return;
    }
    float theta = u * thetaMax;
    c = std::cos(theta);
    s = std::sin(theta);
}

class QuadricSource : public PatchSource {
  public:
    QuadricSource(QuadricType type, std::vector<QuadricParams> keys, std::vector<float> times)
        : type_(type), keys_(std::move(keys)) {
        keyTimes_ = std::move(times);
    }

    void evaluate(const PatchPoint* pts, size_t n, size_t key, Vec3* P, Vec3* dPdu, Vec3* dPdv,
                  Vec3* Ng) const override {
        const float* a = keys_[key].a;
        for (size_t i = 0; i < n; ++i) {
            Vec3 du, dv;
            P[i] = at(a, pts[i].uv.x, pts[i].uv.y, du, dv);
            if (dPdu) dPdu[i] = du;
            if (dPdv) dPdv[i] = dv;
            if (Ng) Ng[i] = glm::cross(du, dv);
        }
    }

    Bound3 bound(const Vec2& lo, const Vec2& hi, size_t key) const override {
        const float* a = keys_[key].a;
        float thetaMax = radians(thetaMaxDeg(a));
        Interval c, s;
        trigRange(lo.x * thetaMax, hi.x * thetaMax, c, s);
        // A surface of revolution: radius rho(v) and height z(v) over [v0, v1].
        Interval rho, z;
        profileRange(a, lo.y, hi.y, rho, z);
        Interval x = mul(rho, c), y = mul(rho, s);
        if (type_ == QuadricType::Hyperboloid) {
            // The profile point rotates with v too: bound by the largest radius.
            x = y = {-rho.hi, rho.hi};
        }
        Bound3 b(Vec3(x.lo, y.lo, z.lo), Vec3(x.hi, y.hi, z.hi));
        b.pad(1e-6f * (1 + b.diagonal()));
        return b;
    }

    void stencil(const PatchPoint& point, Stencil& s) const override {
        // Varying, vertex and facevarying values are given at the four (u, v) corners.
        float u = point.uv.x, v = point.uv.y;
        s.uniform = 0;
        s.nVarying = s.nFaceVarying = 4;
        float w[4] = {(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v};
        for (int k = 0; k < 4; ++k) {
            s.varying[k] = s.faceVarying[k] = k;
            s.varyingW[k] = s.faceVaryingW[k] = w[k];
        }
    }

  private:
    float thetaMaxDeg(const float* a) const {
        switch (type_) {
            case QuadricType::Sphere:
                return a[3];
            case QuadricType::Cone:
                return a[2];
            case QuadricType::Cylinder:
                return a[3];
            case QuadricType::Hyperboloid:
                return a[6];
            case QuadricType::Paraboloid:
                return a[3];
            case QuadricType::Disk:
                return a[2];
            case QuadricType::Torus:
                return a[4];
        }
        return 360;
    }

    // Profile (radius rho, height z) and its v-derivative, for all but the hyperboloid.
    void profile(const float* a, float v, float& rho, float& z, float& drho, float& dz) const {
        switch (type_) {
            case QuadricType::Sphere: {
                float r = a[0];
                float pmin = std::asin(std::clamp(a[1] / r, -1.0f, 1.0f));
                float pmax = std::asin(std::clamp(a[2] / r, -1.0f, 1.0f));
                float phi = pmin + v * (pmax - pmin);
                // At the poles cos(phi) is exactly 0: the patch closes to a point.
                float cp = (v == 0 && a[1] <= -r) || (v == 1 && a[2] >= r) ? 0.0f : std::cos(phi);
                rho = r * cp;
                z = r * std::sin(phi);
                drho = -r * std::sin(phi) * (pmax - pmin);
                dz = r * cp * (pmax - pmin);
                return;
            }
            case QuadricType::Cone:
                rho = a[1] * (1 - v);
                z = v * a[0];
                drho = -a[1];
                dz = a[0];
                return;
            case QuadricType::Cylinder:
                rho = a[0];
                z = a[1] + v * (a[2] - a[1]);
                drho = 0;
                dz = a[2] - a[1];
                return;
            case QuadricType::Paraboloid: {
                float zmin = a[1], zmax = a[2], rmax = a[0];
                z = zmin + v * (zmax - zmin);
                dz = zmax - zmin;
                float q = zmax != 0 ? std::max(0.0f, z / zmax) : 0.0f;
                rho = rmax * std::sqrt(q);
                drho = q > 0 ? rmax * 0.5f / std::sqrt(q) * dz / zmax : 0.0f;
                return;
            }
            case QuadricType::Disk:
                rho = a[1] * (1 - v);
                z = a[0];
                drho = -a[1];
                dz = 0;
                return;
            case QuadricType::Torus: {
                float phimin = radians(a[2]), phimax = radians(a[3]);
                bool full = std::fabs(std::fabs(phimax - phimin) - 2 * kPi) < 1e-6f;
                float phi = phimin + v * (phimax - phimin);
                float c = std::cos(phi), s = std::sin(phi);
                if (v == 0 || (full && v == 1)) {
                    c = std::cos(phimin);
                    s = std::sin(phimin);
                }
                rho = a[0] + a[1] * c;
                z = a[1] * s;
                drho = -a[1] * s * (phimax - phimin);
                dz = a[1] * c * (phimax - phimin);
                return;
            }
            case QuadricType::Hyperboloid:
                break;
        }
        rho = z = drho = dz = 0;
    }

    void profileRange(const float* a, float v0, float v1, Interval& rho, Interval& z) const {
        if (type_ == QuadricType::Hyperboloid) {
            Vec3 p1(a[0], a[1], a[2]), p2(a[3], a[4], a[5]);
            Vec3 q0 = p1 + (p2 - p1) * v0, q1 = p1 + (p2 - p1) * v1;
            float r = std::max(std::hypot(q0.x, q0.y), std::hypot(q1.x, q1.y));
            rho = {0, r};
            z = {std::min(q0.z, q1.z), std::max(q0.z, q1.z)};
            return;
        }
        if (type_ == QuadricType::Sphere || type_ == QuadricType::Torus) {
            // rho and z are (offset) cos and sin of phi: exact extremes over the phi range.
            float r = type_ == QuadricType::Sphere ? a[0] : a[1];
            float base = type_ == QuadricType::Sphere ? 0.0f : a[0];
            float phi0, phi1;
            if (type_ == QuadricType::Sphere) {
                float pmin = std::asin(std::clamp(a[1] / a[0], -1.0f, 1.0f));
                float pmax = std::asin(std::clamp(a[2] / a[0], -1.0f, 1.0f));
                phi0 = pmin + v0 * (pmax - pmin);
                phi1 = pmin + v1 * (pmax - pmin);
            } else {
                float pmin = radians(a[2]), pmax = radians(a[3]);
                phi0 = pmin + v0 * (pmax - pmin);
                phi1 = pmin + v1 * (pmax - pmin);
            }
            Interval c, s;
            trigRange(phi0, phi1, c, s);
            rho = mul({r, r}, c);
            rho = {rho.lo + base, rho.hi + base};
            z = mul({r, r}, s);
            return;
        }
        // The other profiles are monotone in v: the ends are the extremes.
        float r0, z0, r1, z1, dr, dz;
        profile(a, v0, r0, z0, dr, dz);
        profile(a, v1, r1, z1, dr, dz);
        rho = {std::min(r0, r1), std::max(r0, r1)};
        z = {std::min(z0, z1), std::max(z0, z1)};
    }

    Vec3 at(const float* a, float u, float v, Vec3& dPdu, Vec3& dPdv) const {
        float thetaMax = radians(thetaMaxDeg(a));
        float c, s;
        sweep(u, thetaMax, c, s);
        if (type_ == QuadricType::Hyperboloid) {
            Vec3 p1(a[0], a[1], a[2]), p2(a[3], a[4], a[5]);
            Vec3 q = p1 + (p2 - p1) * v;
            Vec3 dq = p2 - p1;
            Vec3 P(q.x * c - q.y * s, q.x * s + q.y * c, q.z);
            dPdu = Vec3(-q.x * s - q.y * c, q.x * c - q.y * s, 0) * thetaMax;
            dPdv = Vec3(dq.x * c - dq.y * s, dq.x * s + dq.y * c, dq.z);
            return P;
        }
        float rho, z, drho, dz;
        profile(a, v, rho, z, drho, dz);
        dPdu = Vec3(-rho * s, rho * c, 0) * thetaMax;
        dPdv = Vec3(drho * c, drho * s, dz);
        return Vec3(rho * c, rho * s, z);
    }

    QuadricType type_;
    std::vector<QuadricParams> keys_;
};

}  // namespace

std::shared_ptr<PatchSource> makeQuadric(QuadricType type, std::vector<QuadricParams> keys,
                                         std::vector<float> keyTimes) {
    return std::make_shared<QuadricSource>(type, std::move(keys), std::move(keyTimes));
}

// ---- The RIB request's builder (the geometry table's row, table.cpp).
// Sphere, Cone, Cylinder, Hyperboloid, Paraboloid, Disk, Torus (RISpec 3.2 §5.3).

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
