#include "primvars.h"

namespace reyes {

Primvars::Primvars(const ParamList& params, int nColor) {
    for (const Param& p : params) {
        if (p.name == "P" || p.name == "Pw" || p.name == "Pz") continue;
        Var v;
        v.name = p.name;
        v.decl = p.decl;
        if (p.isString()) {
            v.strings = p.strings;
            v.size = p.decl.arraySize;
        } else if (p.isInt()) {
            v.values.assign(p.ints.begin(), p.ints.end());
            v.size = p.decl.arraySize;
        } else if (p.decl.type == ParamType::Color && nColor != 3) {
            // Keep the first three samples of each colour.
            int n = p.decl.arraySize;
            size_t elements = p.floats.size() / size_t(nColor * n);
            for (size_t e = 0; e < elements * size_t(n); ++e)
                for (int c = 0; c < 3; ++c)
                    v.values.push_back(c < nColor ? p.floats[e * size_t(nColor) + size_t(c)] : 0.0f);
            v.size = 3 * n;
        } else {
            v.values = p.floats;
            v.size = p.decl.elementSize(3);
        }
        vars.push_back(std::move(v));
    }
}

const Primvars::Var* Primvars::find(const std::string& name) const {
    for (const Var& v : vars)
        if (v.name == name) return &v;
    return nullptr;
}

namespace {

// Interpolates one variable at one vertex into out[0..size).
void interpolate(const Primvars::Var& v, const Stencil& s, float* out) {
    const int n = v.size;
    auto blend = [&](int count, const int* idx, const float* w) {
        for (int c = 0; c < n; ++c) out[c] = 0.0f;
        for (int k = 0; k < count; ++k) {
            const float* src = &v.values[size_t(idx[k]) * size_t(n)];
            for (int c = 0; c < n; ++c) out[c] += w[k] * src[c];
        }
    };
    switch (v.decl.storage) {
        case StorageClass::Constant:
            for (int c = 0; c < n; ++c) out[c] = v.values[size_t(c)];
            break;
        case StorageClass::Uniform:
            for (int c = 0; c < n; ++c) out[c] = v.values[size_t(s.uniform) * size_t(n) + size_t(c)];
            break;
        case StorageClass::Varying: blend(s.nVarying, s.varying, s.varyingW); break;
        case StorageClass::FaceVarying:
        case StorageClass::FaceVertex: blend(s.nFaceVarying, s.faceVarying, s.faceVaryingW); break;
        case StorageClass::Vertex:
            if (s.nVertex > 0) blend(s.nVertex, s.vertex, s.vertexW);
            else blend(s.nVarying, s.varying, s.varyingW);
            break;
    }
}

}  // namespace

void Primvars::apply(const std::vector<Stencil>& stencils, DicedGrid& g) const {
    const size_t count = stencils.size();
    for (const Var& v : vars) {
        bool uniformValue = v.decl.storage == StorageClass::Constant ||
                            v.decl.storage == StorageClass::Uniform;
        if (!v.strings.empty() || v.decl.type == ParamType::String) {
            GridVar gv;
            gv.name = v.name;
            gv.decl = v.decl;
            gv.uniform = true;
            size_t first = v.decl.storage == StorageClass::Uniform && !stencils.empty()
                               ? size_t(stencils[0].uniform) * size_t(v.size)
                               : 0;
            for (int k = 0; k < v.size && first + size_t(k) < v.strings.size(); ++k)
                gv.strings.push_back(v.strings[first + size_t(k)]);
            g.vars.push_back(std::move(gv));
            continue;
        }
        std::vector<float> values(count * size_t(v.size));
        for (size_t i = 0; i < count; ++i) interpolate(v, stencils[i], &values[i * size_t(v.size)]);
        auto vec3At = [&](size_t i) {
            return Vec3(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
        };
        if (v.name == "s" && v.size == 1) {
            g.s = std::move(values);
        } else if (v.name == "t" && v.size == 1) {
            g.t = std::move(values);
        } else if (v.name == "st" && v.size == 2) {
            g.s.resize(count);
            g.t.resize(count);
            for (size_t i = 0; i < count; ++i) {
                g.s[i] = values[2 * i];
                g.t[i] = values[2 * i + 1];
            }
        } else if ((v.name == "Cs" || v.name == "Os") && v.size == 3) {
            auto& dst = v.name == "Cs" ? g.Cs : g.Os;
            dst.resize(count);
            for (size_t i = 0; i < count; ++i) dst[i] = vec3At(i);
            if (uniformValue) g.uniformColor = true;
        } else if (v.name == "N" && v.size == 3) {
            g.N.resize(count);
            for (size_t i = 0; i < count; ++i) g.N[i] = vec3At(i);
            g.hasN = true;
        } else {
            GridVar gv;
            gv.name = v.name;
            gv.decl = v.decl;
            gv.components = v.size;
            gv.uniform = uniformValue;
            if (uniformValue) values.resize(size_t(v.size));
            gv.values = std::move(values);
            g.vars.push_back(std::move(gv));
        }
    }
}

void defaultTextureCoordinates(const float c[8], DicedGrid& g) {
    size_t n = g.count();
    if (g.s.size() == n && g.t.size() == n) return;
    bool needS = g.s.size() != n, needT = g.t.size() != n;
    if (needS) g.s.resize(n);
    if (needT) g.t.resize(n);
    for (size_t i = 0; i < n; ++i) {
        float u = g.u[i], v = g.v[i];
        float w00 = (1 - u) * (1 - v), w10 = u * (1 - v), w01 = (1 - u) * v, w11 = u * v;
        if (needS) g.s[i] = w00 * c[0] + w10 * c[2] + w01 * c[4] + w11 * c[6];
        if (needT) g.t[i] = w00 * c[1] + w10 * c[3] + w01 * c[5] + w11 * c[7];
    }
}

}  // namespace reyes
