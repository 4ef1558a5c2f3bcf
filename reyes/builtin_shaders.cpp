#include "builtin_shaders.h"

#include <cmath>

namespace reyes {

namespace {

float paramFloat(const ParamList& p, const char* name, float fallback) {
    return p.getFloat(name, fallback);
}

Vec3 paramVec3(const ParamList& params, const char* name, Vec3 fallback) {
    const Param* p = params.find(name);
    if (!p || p->floats.size() < 3) return fallback;
    return Vec3(p->floats[0], p->floats[1], p->floats[2]);
}

Vec3 normalizeOr(const Vec3& v, const Vec3& fallback) {
    float l = glm::length(v);
    return l > 0 ? v / l : fallback;
}

// faceforward(normalize(N), I): the side of the surface the eye sees.
Vec3 facing(const ShadingGrid& g, size_t i) {
    Vec3 n = normalizeOr(g.N[i], Vec3(0, 0, -1));
    return glm::dot(n, g.I[i]) > 0 ? -n : n;
}

// The illuminance sums of RISpec: ambient(), diffuse(Nf), specular(Nf, V, roughness).
struct LightSums {
    std::vector<Vec3> ambient, diffuse, specular;
};

LightSums gatherLight(const ShadingGrid& g, const ShadingServices& services, float roughness,
                      bool wantSpecular) {
    size_t n = g.count();
    LightSums s;
    s.ambient.assign(n, Vec3(0.0f));
    s.diffuse.assign(n, Vec3(0.0f));
    if (wantSpecular) s.specular.assign(n, Vec3(0.0f));
    LightSample light;
    float exponent = 1.0f / std::max(roughness, 1e-4f);
    for (size_t l = 0; l < services.lightCount(); ++l) {
        services.illuminate(l, g, light);
        for (size_t i = 0; i < n; ++i) {
            if (light.ambient) {
                s.ambient[i] += light.Cl[i];
                continue;
            }
            Vec3 Nf = facing(g, i);
            Vec3 L = normalizeOr(light.L[i], Vec3(0.0f));
            float cosine = glm::dot(Nf, L);
            if (cosine <= 0) continue;  // illuminance's hemisphere around Nf
            s.diffuse[i] += light.Cl[i] * cosine;
            if (wantSpecular) {
                Vec3 V = -normalizeOr(g.I[i], Vec3(0, 0, 1));
                Vec3 H = normalizeOr(L + V, Nf);
                s.specular[i] += light.Cl[i] * std::pow(std::max(0.0f, glm::dot(Nf, H)), exponent);
            }
        }
    }
    return s;
}

class ConstantSurface : public Shader {
public:
    void run(ShadingGrid& g, const ShadingServices&) const override {
        for (size_t i = 0; i < g.count(); ++i) {
            g.Oi[i] = g.Os[i];
            g.Ci[i] = g.Os[i] * g.Cs[i];
        }
    }
};

class DefaultSurface : public Shader {
public:
    explicit DefaultSurface(const ParamList& p)
        : Kd_(paramFloat(p, "Kd", 0.8f)), Ka_(paramFloat(p, "Ka", 0.2f)) {}
    void run(ShadingGrid& g, const ShadingServices&) const override {
        // RISpec defaultsurface: lit from the eye.
        for (size_t i = 0; i < g.count(); ++i) {
            float d = glm::dot(normalizeOr(g.I[i], Vec3(0, 0, 1)), normalizeOr(g.N[i], Vec3(0, 0, 1)));
            g.Oi[i] = g.Os[i];
            g.Ci[i] = g.Os[i] * g.Cs[i] * (Ka_ + Kd_ * d * d);
        }
    }

private:
    float Kd_, Ka_;
};

class MatteSurface : public Shader {
public:
    explicit MatteSurface(const ParamList& p)
        : Ka_(paramFloat(p, "Ka", 1.0f)), Kd_(paramFloat(p, "Kd", 1.0f)) {}
    void run(ShadingGrid& g, const ShadingServices& services) const override {
        LightSums s = gatherLight(g, services, 1.0f, false);
        for (size_t i = 0; i < g.count(); ++i) {
            g.Oi[i] = g.Os[i];
            g.Ci[i] = g.Os[i] * g.Cs[i] * (Ka_ * s.ambient[i] + Kd_ * s.diffuse[i]);
        }
    }

private:
    float Ka_, Kd_;
};

class PlasticSurface : public Shader {
public:
    explicit PlasticSurface(const ParamList& p)
        : Ks_(paramFloat(p, "Ks", 0.5f)), Kd_(paramFloat(p, "Kd", 0.5f)),
          Ka_(paramFloat(p, "Ka", 1.0f)), roughness_(paramFloat(p, "roughness", 0.1f)),
          specular_(paramVec3(p, "specularcolor", Vec3(1.0f))) {}
    void run(ShadingGrid& g, const ShadingServices& services) const override {
        LightSums s = gatherLight(g, services, roughness_, true);
        for (size_t i = 0; i < g.count(); ++i) {
            g.Oi[i] = g.Os[i];
            g.Ci[i] = g.Os[i] * (g.Cs[i] * (Ka_ * s.ambient[i] + Kd_ * s.diffuse[i]) +
                                 specular_ * Ks_ * s.specular[i]);
        }
    }

private:
    float Ks_, Kd_, Ka_, roughness_;
    Vec3 specular_;
};

class AmbientLight : public LightShader {
public:
    explicit AmbientLight(const ParamList& p)
        : color_(paramFloat(p, "intensity", 1.0f) * paramVec3(p, "lightcolor", Vec3(1.0f))) {}
    void illuminate(const ShadingGrid& g, LightSample& out) const override {
        out.ambient = true;
        out.Cl.assign(g.count(), color_);
        out.L.assign(g.count(), Vec3(0.0f));
    }

private:
    Vec3 color_;
};

class DistantLight : public LightShader {
public:
    DistantLight(const ParamList& p, const Mat4& toCamera)
        : color_(paramFloat(p, "intensity", 1.0f) * paramVec3(p, "lightcolor", Vec3(1.0f))) {
        Vec3 from = transformPoint(toCamera, paramVec3(p, "from", Vec3(0.0f)));
        Vec3 to = transformPoint(toCamera, paramVec3(p, "to", Vec3(0, 0, 1)));
        towardsLight_ = from - to;  // solar(to - from): light travels from `from` to `to`
    }
    void illuminate(const ShadingGrid& g, LightSample& out) const override {
        out.ambient = false;
        out.Cl.assign(g.count(), color_);
        out.L.assign(g.count(), towardsLight_);
    }

private:
    Vec3 color_, towardsLight_;
};

class PointLight : public LightShader {
public:
    PointLight(const ParamList& p, const Mat4& toCamera, bool spot)
        : color_(paramFloat(p, "intensity", 1.0f) * paramVec3(p, "lightcolor", Vec3(1.0f))),
          spot_(spot) {
        from_ = transformPoint(toCamera, paramVec3(p, "from", Vec3(0.0f)));
        Vec3 to = transformPoint(toCamera, paramVec3(p, "to", Vec3(0, 0, 1)));
        axis_ = normalizeOr(to - from_, Vec3(0, 0, 1));
        cosOuter_ = std::cos(paramFloat(p, "coneangle", radians(30.0f)));
        cosInner_ = std::cos(paramFloat(p, "coneangle", radians(30.0f)) -
                             paramFloat(p, "conedeltaangle", radians(5.0f)));
        beam_ = paramFloat(p, "beamdistribution", 2.0f);
    }
    void illuminate(const ShadingGrid& g, LightSample& out) const override {
        size_t n = g.count();
        out.ambient = false;
        out.Cl.resize(n);
        out.L.resize(n);
        for (size_t i = 0; i < n; ++i) {
            Vec3 L = from_ - g.P[i];
            float d2 = std::max(glm::dot(L, L), 1e-12f);
            Vec3 c = color_ / d2;  // inverse square falloff
            if (spot_) {
                // spotlight: pow(cos, beamdistribution) inside a smooth cone edge.
                float cosine = glm::dot(-L, axis_) / std::sqrt(d2);
                float edge = cosInner_ > cosOuter_
                                 ? std::clamp((cosine - cosOuter_) / (cosInner_ - cosOuter_), 0.0f, 1.0f)
                                 : (cosine >= cosOuter_ ? 1.0f : 0.0f);
                edge = edge * edge * (3 - 2 * edge);
                c *= std::pow(std::max(cosine, 0.0f), beam_) * edge;
            }
            out.Cl[i] = c;
            out.L[i] = L;
        }
    }

private:
    Vec3 color_, from_, axis_;
    float cosOuter_, cosInner_, beam_;
    bool spot_;
};

}  // namespace

std::shared_ptr<const Shader> makeBuiltinSurface(const ShaderBinding* b, bool* known) {
    if (known) *known = true;
    if (!b) return std::make_shared<DefaultSurface>(ParamList{});
    const std::string& n = b->name;
    if (n == "constant") return std::make_shared<ConstantSurface>();
    if (n == "matte") return std::make_shared<MatteSurface>(b->params);
    if (n == "plastic") return std::make_shared<PlasticSurface>(b->params);
    if (n == "defaultsurface") return std::make_shared<DefaultSurface>(b->params);
    if (known) *known = false;
    return std::make_shared<DefaultSurface>(ParamList{});
}

std::shared_ptr<const LightShader> makeBuiltinLight(const ShaderBinding& b,
                                                    const Mat4& toCamera, bool* known) {
    if (known) *known = true;
    const std::string& n = b.name;
    if (n == "ambientlight") return std::make_shared<AmbientLight>(b.params);
    if (n == "distantlight") return std::make_shared<DistantLight>(b.params, toCamera);
    if (n == "pointlight") return std::make_shared<PointLight>(b.params, toCamera, false);
    if (n == "spotlight") return std::make_shared<PointLight>(b.params, toCamera, true);
    if (known) *known = false;
    return nullptr;
}

}  // namespace reyes
