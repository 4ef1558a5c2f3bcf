// Geometric built-ins (RISpec 3.2 §15.2), coordinate-space and colour-space transformations,
// and derivatives over the grid (§15.1 Du, Dv, Deriv, area, calculatenormal).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <glm/gtc/matrix_transform.hpp>

#include "shading/shadeops.h"
#include "shading/vm.h"
#include "util/diagnostics.h"

namespace reyes::sl {

namespace {

void opXcomp(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) { at(vm, in.dst, i) = at(vm, in.args[0], i, 0); });
}
void opYcomp(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) { at(vm, in.dst, i) = at(vm, in.args[0], i, 1); });
}
void opZcomp(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) { at(vm, in.dst, i) = at(vm, in.args[0], i, 2); });
}
void opComp(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) {
        int c = std::clamp(int(at(vm, in.args[1], i)), 0, 2);
        at(vm, in.dst, i) = at(vm, in.args[0], i, c);
    });
}
void opLength(Vm& vm, const Instr& in) {
    vm.forResult(in.dst,
                 [&](size_t i) { at(vm, in.dst, i) = glm::length(vec(vm, in.args[0], i)); });
}
void opDistance(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) {
        at(vm, in.dst, i) = glm::length(vec(vm, in.args[0], i) - vec(vm, in.args[1], i));
    });
}
void opNormalize(Vm& vm, const Instr& in) {
    const TripleView a(vm, in.args[0]), d(vm, in.dst);
    vm.forResult(in.dst, [&](size_t i) { d.set(i, normalized(a[i])); });
}
// faceforward(N, I [, Nref]): N flipped to face against I (sign(-I . Nref) N).
void opFaceforward(Vm& vm, const Instr& in) {
    const int nref = in.args.size() > 2 ? in.args[2] : in.args[0];
    const TripleView n(vm, in.args[0]), incident(vm, in.args[1]), r(vm, nref), d(vm, in.dst);
    vm.forResult(in.dst, [&](size_t i) {
        ShadeVec N = n[i];
        d.set(i, glm::dot(incident[i], r[i]) > 0 ? -N : N);
    });
}
// shadingnormal(N) (PRMan): N normalised and turned to face the incident ray, as
// faceforward(normalize(N), I) does.
void opShadingnormal(Vm& vm, const Instr& in) {
    const TripleView n(vm, in.args[0]), d(vm, in.dst);
    const std::vector<ShadeVec>& I = vm.grid().I;
    vm.forResult(in.dst, [&](size_t i) {
        ShadeVec N = n[i];
        const float len = glm::length(N);
        if (len > 0) N /= len;
        d.set(i, i < I.size() && glm::dot(I[i], N) > 0 ? -N : N);
    });
}
// reflect(I, N) = I - 2 (I . N) N
void opReflect(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) {
        ShadeVec I = vec(vm, in.args[0], i), N = vec(vm, in.args[1], i);
        setVec(vm, in.dst, i, I - 2.0f * glm::dot(I, N) * N);
    });
}
// refract(I, N, eta): RISpec's formula; zero on total internal reflection.
void opRefract(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) {
        ShadeVec I = vec(vm, in.args[0], i), N = vec(vm, in.args[1], i);
        float eta = at(vm, in.args[2], i);
        float IdotN = glm::dot(I, N);
        float k = 1 - eta * eta * (1 - IdotN * IdotN);
        setVec(vm, in.dst, i, k < 0 ? ShadeVec(0.0f) : eta * I - (eta * IdotN + std::sqrt(k)) * N);
    });
}
// depth(P) (RISpec 3.2 §15.2): camera-space z as a fraction of the way from the near to the
// far clipping plane (option "Clipping"); z itself when the renderer does not say.
void opDepth(Vm& vm, const Instr& in) {
    ShaderValue clip;
    float near = 0, far = 1;
    if (vm.services() && vm.services()->option("Clipping", clip) && clip.floats.size() == 2 &&
        clip.floats[1] > clip.floats[0]) {
        near = clip.floats[0];
        far = clip.floats[1];
    }
    const int p = in.args[0];
    vm.forResult(in.dst, [&](size_t i) {
        at(vm, in.dst, i) = (at(vm, p, vm.varying(p) ? i : 0, 2) - near) / (far - near);
    });
}

// --- Spaces ---

enum class Kind { Point, Vector, Normal };

bool spaceMatrix(Vm& vm, const std::string& from, const std::string& to, glm::mat4& m) {
    if (from == to) {
        m = glm::mat4(1.0f);
        return true;
    }
    // "shader" is the running shader's own space: through "current" to anything else.
    if (from == "shader" || to == "shader") {
        glm::mat4 toCurrent = from == "shader" ? vm.shaderToCurrent : glm::mat4(1.0f);
        glm::mat4 fromCurrent = to == "shader" ? glm::inverse(vm.shaderToCurrent) : glm::mat4(1.0f);
        glm::mat4 a(1.0f), b(1.0f);
        if (from != "shader" && !spaceMatrix(vm, from, "current", a)) return false;
        if (to != "shader" && !spaceMatrix(vm, "current", to, b)) return false;
        m = b * fromCurrent * toCurrent * a;
        return true;
    }
    if (vm.services() && vm.services()->transformMatrix(from, to, m)) return true;
    const bool cur = (from == "current" || from == "camera") && (to == "current" || to == "camera");
    m = glm::mat4(1.0f);
    return cur;
}

ShadeVec apply(const glm::mat4& m, const ShadeVec& v, Kind kind) {
    if (kind == Kind::Point) {
        glm::vec4 p = m * glm::vec4(v, 1.0f);
        return p.w != 0 && p.w != 1 ? ShadeVec(p) / p.w : ShadeVec(p);
    }
    if (kind == Kind::Vector) return ShadeVec(m * glm::vec4(v, 0.0f));
    return ShadeVec(glm::transpose(glm::inverse(m)) * glm::vec4(v, 0.0f));
}

// transform("to", p) and transform("from", "to", p), and their vector and normal forms.
template <Kind K>
void opTransformSpaces(Vm& vm, const Instr& in) {
    const bool two = in.args.size() == 3;
    std::string from = two ? vm.str(in.args[0]) : "current";
    std::string to = vm.str(in.args[two ? 1 : 0]);
    int p = in.args.back();
    glm::mat4 m(1.0f);
    if (!spaceMatrix(vm, from, to, m)) {
        // An unknown space leaves the value as it is (RISpec: an error; reported once here).
        runtimeWarningOnce(in.loc,
                           "unknown space \"" + from + "\" or \"" + to + "\"; not transformed");
    }
    vm.forResult(in.dst, [&](size_t i) { setVec(vm, in.dst, i, apply(m, vec(vm, p, i), K)); });
}

glm::mat4 matrixAt(Vm& vm, int r, size_t i) {
    glm::mat4 m;
    const float* d = vm.data(r) + i * vm.stride(r);
    // RISpec matrices are row-major for row vectors: the same numbers column-major for columns.
    for (int k = 0; k < 16; ++k) m[k / 4][k % 4] = d[k];
    return m;
}

template <Kind K>
void opTransformMatrix(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) {
        setVec(vm, in.dst, i, apply(matrixAt(vm, in.args[0], i), vec(vm, in.args[1], i), K));
    });
}

// matrix "space" m: m's transformation, then "space" to "current" (RISpec 3.2 §11.4; so
// matrix "shader" 1 is the shader-to-current matrix).
void opMatrixSpace(Vm& vm, const Instr& in) {
    glm::mat4 toCurrent(1.0f);
    const std::string& space = vm.str(in.args[0]);
    if (!spaceMatrix(vm, space, "current", toCurrent)) {
        runtimeWarningOnce(in.loc, "unknown space \"" + space + "\"; matrix taken as current");
    }
    const int m = in.args[1];
    vm.forResult(in.dst, [&](size_t i) {
        glm::mat4 r = toCurrent * matrixAt(vm, m, vm.varying(m) ? i : 0);
        float* d = vm.data(in.dst) + i * vm.stride(in.dst);
        for (int k = 0; k < 16; ++k) d[k] = r[k / 4][k % 4];
    });
}

// --- Colour spaces (RISpec 3.2 §15.3: rgb hsv hsl xyz XYZ yiq xyY) ---

ShadeVec rgbToHsv(ShadeVec c) {
    float mx = std::max({c.x, c.y, c.z}), mn = std::min({c.x, c.y, c.z}), d = mx - mn;
    float h = 0;
    if (d > 0) {
        if (mx == c.x)
            h = std::fmod((c.y - c.z) / d + 6.0f, 6.0f);
        else if (mx == c.y)
            h = (c.z - c.x) / d + 2;
        else
            h = (c.x - c.y) / d + 4;
        h /= 6;
    }
    return ShadeVec(h, mx > 0 ? d / mx : 0.0f, mx);
}
ShadeVec hsvToRgb(ShadeVec c) {
    float h = (c.x - std::floor(c.x)) * 6, s = c.y, v = c.z;
    int k = int(h) % 6;
    float f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    switch (k) {
        case 0:
            return {v, t, p};
        case 1:
            return {q, v, p};
        case 2:
            return {p, v, t};
        case 3:
            return {p, q, v};
        case 4:
            return {t, p, v};
        default:
            return {v, p, q};
    }
}
ShadeVec rgbToHsl(ShadeVec c) {
    float mx = std::max({c.x, c.y, c.z}), mn = std::min({c.x, c.y, c.z});
    float l = (mx + mn) / 2, d = mx - mn;
    ShadeVec hsv = rgbToHsv(c);
    float s = d == 0 ? 0 : d / (1 - std::fabs(2 * l - 1));
    return {hsv.x, s, l};
}
ShadeVec hslToRgb(ShadeVec c) {
    float h = c.x, s = c.y, l = c.z;
    float v = l + s * std::min(l, 1 - l);
    float sv = v == 0 ? 0 : 2 * (1 - l / v);
    return hsvToRgb({h, sv, v});
}
// CIE XYZ of linear Rec.709 primaries, D65.
ShadeVec rgbToXyz(ShadeVec c) {
    return {0.412453f * c.x + 0.357580f * c.y + 0.180423f * c.z,
            0.212671f * c.x + 0.715160f * c.y + 0.072169f * c.z,
            0.019334f * c.x + 0.119193f * c.y + 0.950227f * c.z};
}
ShadeVec xyzToRgb(ShadeVec c) {
    return {3.240479f * c.x - 1.537150f * c.y - 0.498535f * c.z,
            -0.969256f * c.x + 1.875992f * c.y + 0.041556f * c.z,
            0.055648f * c.x - 0.204043f * c.y + 1.057311f * c.z};
}
ShadeVec rgbToYiq(ShadeVec c) {
    return {0.299f * c.x + 0.587f * c.y + 0.114f * c.z, 0.596f * c.x - 0.274f * c.y - 0.322f * c.z,
            0.211f * c.x - 0.523f * c.y + 0.312f * c.z};
}
ShadeVec yiqToRgb(ShadeVec c) {
    return {c.x + 0.956f * c.y + 0.621f * c.z, c.x - 0.272f * c.y - 0.647f * c.z,
            c.x - 1.105f * c.y + 1.702f * c.z};
}
ShadeVec rgbToxyY(ShadeVec c) {
    ShadeVec X = rgbToXyz(c);
    float s = X.x + X.y + X.z;
    return s > 0 ? ShadeVec(X.x / s, X.y / s, X.y) : ShadeVec(0.0f);
}
ShadeVec xyYToRgb(ShadeVec c) {
    if (c.y == 0) return ShadeVec(0.0f);
    return xyzToRgb({c.x * c.z / c.y, c.z, (1 - c.x - c.y) * c.z / c.y});
}

bool toRgb(const std::string& space, ShadeVec& c) {
    if (space == "rgb") return true;
    if (space == "hsv")
        c = hsvToRgb(c);
    else if (space == "hsl")
        c = hslToRgb(c);
    else if (space == "xyz" || space == "XYZ")
        c = xyzToRgb(c);
    else if (space == "yiq")
        c = yiqToRgb(c);
    else if (space == "xyY")
        c = xyYToRgb(c);
    else
        return false;
    return true;
}
bool fromRgb(const std::string& space, ShadeVec& c) {
    if (space == "rgb") return true;
    if (space == "hsv")
        c = rgbToHsv(c);
    else if (space == "hsl")
        c = rgbToHsl(c);
    else if (space == "xyz" || space == "XYZ")
        c = rgbToXyz(c);
    else if (space == "yiq")
        c = rgbToYiq(c);
    else if (space == "xyY")
        c = rgbToxyY(c);
    else
        return false;
    return true;
}

// ctransform("to", c) from rgb, ctransform("from", "to", c).
void opCtransform(Vm& vm, const Instr& in) {
    const bool two = in.args.size() == 3;
    std::string from = two ? vm.str(in.args[0]) : "rgb";
    std::string to = vm.str(in.args[two ? 1 : 0]);
    int c = in.args.back();
    vm.forResult(in.dst, [&](size_t i) {
        ShadeVec v = vec(vm, c, i);
        toRgb(from, v);
        fromRgb(to, v);
        setVec(vm, in.dst, i, v);
    });
}

// --- Derivatives over the grid: centred inside, one-sided at the borders ---

// The values of register r at every point (uniform: the same everywhere).
std::vector<ShadeVec> gather(Vm& vm, int r, int comps) {
    size_t n = vm.points();
    std::vector<ShadeVec> out(n);
    for (size_t i = 0; i < n; ++i) {
        size_t k = vm.varying(r) ? i : 0;
        out[i] = comps == 1 ? ShadeVec(at(vm, r, k), 0, 0) : vec(vm, r, k);
    }
    return out;
}

void derivative(Vm& vm, const Instr& in, bool inU) {
    const int r = in.args[0];
    const int comps = components(vm.program().regs[size_t(r)].type);
    ShadingGrid& g = vm.grid();
    if (g.count() != vm.points()) {
        vm.forResult(in.dst, [&](size_t i) {
            for (int c = 0; c < in.comps; ++c) at(vm, in.dst, i, c) = 0;
        });
        return;
    }
    std::vector<ShadeVec> values = gather(vm, r, comps), du, dv;
    gridDerivatives(g, values, du, dv);
    const std::vector<ShadeVec>& d = inU ? du : dv;
    vm.forResult(in.dst, [&](size_t i) {
        for (int c = 0; c < in.comps; ++c) at(vm, in.dst, i, c) = d[i][c];
    });
}
void opDu(Vm& vm, const Instr& in) {
    derivative(vm, in, true);
}
void opDv(Vm& vm, const Instr& in) {
    derivative(vm, in, false);
}

// Deriv(num, den): d num / d den along the grid, from the u and v derivatives.
void opDeriv(Vm& vm, const Instr& in) {
    ShadingGrid& g = vm.grid();
    const int num = in.args[0], den = in.args[1];
    const int comps = components(vm.program().regs[size_t(num)].type);
    std::vector<ShadeVec> a = gather(vm, num, comps), b = gather(vm, den, 1), dau, dav, dbu, dbv;
    gridDerivatives(g, a, dau, dav);
    gridDerivatives(g, b, dbu, dbv);
    vm.forResult(in.dst, [&](size_t i) {
        for (int c = 0; c < in.comps; ++c) {
            float du = dbu[i].x != 0 ? dau[i][c] / dbu[i].x : 0.0f;
            float dv = dbv[i].x != 0 ? dav[i][c] / dbv[i].x : 0.0f;
            at(vm, in.dst, i, c) = du + dv;
        }
    });
}

// filterwidth(x) (PRMan, 3Delight; the filterwidth.h macro of the Advanced RenderMan book):
// how much x changes across one micropolygon, |Du(x) du| + |Dv(x) dv|.
void opFilterwidth(Vm& vm, const Instr& in) {
    ShadingGrid& g = vm.grid();
    std::vector<ShadeVec> x = gather(vm, in.args[0], 1), dxu, dxv;
    gridDerivatives(g, x, dxu, dxv);
    vm.forResult(in.dst, [&](size_t i) {
        at(vm, in.dst, i) = std::fabs(dxu[i].x * g.du) + std::fabs(dxv[i].x * g.dv);
    });
}

// calculatenormal(P) = Du(P) ^ Dv(P); area(P) = length(Du(P) du ^ Dv(P) dv).
void opCalculatenormal(Vm& vm, const Instr& in) {
    std::vector<ShadeVec> p = gather(vm, in.args[0], 3), n;
    calculateNormals(vm.grid(), p, n);
    const float sign = vm.grid().flipCalculatedNormals ? -1.0f : 1.0f;
    vm.forResult(in.dst, [&](size_t i) { setVec(vm, in.dst, i, sign * n[i]); });
}
void opArea(Vm& vm, const Instr& in) {
    ShadingGrid& g = vm.grid();
    std::vector<ShadeVec> p = gather(vm, in.args[0], 3), du, dv;
    gridDerivatives(g, p, du, dv);
    vm.forResult(in.dst, [&](size_t i) {
        at(vm, in.dst, i) = glm::length(glm::cross(du[i] * g.du, dv[i] * g.dv));
    });
}

}  // namespace

void addGeometryBuiltins(std::vector<Builtin>& out) {
    using A = Arg;
    out.push_back({"xcomp", A::Float, {A::Triple}, opXcomp});
    out.push_back({"ycomp", A::Float, {A::Triple}, opYcomp});
    out.push_back({"zcomp", A::Float, {A::Triple}, opZcomp});
    out.push_back({"comp", A::Float, {A::Triple, A::Float}, opComp});
    out.push_back({"length", A::Float, {A::Point}, opLength});
    out.push_back({"distance", A::Float, {A::Point, A::Point}, opDistance});
    out.push_back({"normalize", A::Triple, {A::Point}, opNormalize});
    out.push_back({"faceforward", A::Triple, {A::Point, A::Point}, opFaceforward});
    out.push_back({"faceforward", A::Triple, {A::Point, A::Point, A::Point}, opFaceforward});
    out.push_back({"shadingnormal", A::Triple, {A::Point}, opShadingnormal, true});
    out.push_back({"reflect", A::Point, {A::Point, A::Point}, opReflect});
    out.push_back({"refract", A::Point, {A::Point, A::Point, A::Float}, opRefract});
    out.push_back({"depth", A::Float, {A::Point}, opDepth});
    out.push_back({"transform", A::Point, {A::String, A::Point}, opTransformSpaces<Kind::Point>});
    out.push_back(
        {"transform", A::Point, {A::String, A::String, A::Point}, opTransformSpaces<Kind::Point>});
    out.push_back({"transform", A::Point, {A::Matrix, A::Point}, opTransformMatrix<Kind::Point>});
    out.push_back({"vtransform", A::Point, {A::String, A::Point}, opTransformSpaces<Kind::Vector>});
    out.push_back({"vtransform",
                   A::Point,
                   {A::String, A::String, A::Point},
                   opTransformSpaces<Kind::Vector>});
    out.push_back({"vtransform", A::Point, {A::Matrix, A::Point}, opTransformMatrix<Kind::Vector>});
    out.push_back({"__matrixspace", A::Matrix, {A::String, A::Matrix}, opMatrixSpace});
    out.push_back({"ntransform", A::Point, {A::String, A::Point}, opTransformSpaces<Kind::Normal>});
    out.push_back({"ntransform",
                   A::Point,
                   {A::String, A::String, A::Point},
                   opTransformSpaces<Kind::Normal>});
    out.push_back({"ntransform", A::Point, {A::Matrix, A::Point}, opTransformMatrix<Kind::Normal>});
    out.push_back({"ctransform", A::Color, {A::String, A::Color}, opCtransform});
    out.push_back({"ctransform", A::Color, {A::String, A::String, A::Color}, opCtransform});
    out.push_back({"Du", A::Float, {A::Float}, opDu, true});
    out.push_back({"Du", A::Triple, {A::Triple}, opDu, true});
    out.push_back({"Dv", A::Float, {A::Float}, opDv, true});
    out.push_back({"Dv", A::Triple, {A::Triple}, opDv, true});
    out.push_back({"Deriv", A::Float, {A::Float, A::Float}, opDeriv, true});
    out.push_back({"Deriv", A::Triple, {A::Triple, A::Float}, opDeriv, true});
    out.push_back({"calculatenormal", A::Point, {A::Point}, opCalculatenormal, true});
    out.push_back({"area", A::Float, {A::Point}, opArea, true});
    out.push_back({"filterwidth", A::Float, {A::Float}, opFilterwidth, true});
}

}  // namespace reyes::sl

namespace reyes::sl {

namespace {

// Writes a float or triple output argument at point i (uniform outputs once).
void put(Vm& vm, int reg, size_t i, const ShadeVec& v, int comps) {
    size_t k = vm.varying(reg) ? i : 0;
    for (int c = 0; c < comps; ++c) at(vm, reg, k, c) = v[c];
}

// fresnel(I, N, eta, output Kr, output Kt [, output R, output T]) (RISpec 3.2 §15.2): the
// dielectric reflection and transmission coefficients (unpolarised), and the directions.
void opFresnel(Vm& vm, const Instr& in) {
    vm.forActive([&](size_t i) {
        ShadeVec I = glm::normalize(vec(vm, in.args[0], vm.varying(in.args[0]) ? i : 0));
        ShadeVec N = glm::normalize(vec(vm, in.args[1], vm.varying(in.args[1]) ? i : 0));
        float eta = at(vm, in.args[2], vm.varying(in.args[2]) ? i : 0);
        float c = -glm::dot(I, N);
        float k = 1 - eta * eta * (1 - c * c);
        float kr = 1, kt = 0;
        ShadeVec T(0.0f);
        if (k >= 0) {
            float ct = std::sqrt(k);
            float rs = (eta * c - ct) / (eta * c + ct), rp = (c - eta * ct) / (c + eta * ct);
            kr = std::clamp(0.5f * (rs * rs + rp * rp), 0.0f, 1.0f);
            kt = 1 - kr;
            T = eta * I + (eta * c - ct) * N;
        }
        ShadeVec R = I + 2.0f * c * N;
        put(vm, in.args[3], i, ShadeVec(kr), 1);
        put(vm, in.args[4], i, ShadeVec(kt), 1);
        if (in.args.size() > 5) put(vm, in.args[5], i, R, 3);
        if (in.args.size() > 6) put(vm, in.args[6], i, T, 3);
    });
}

// setxcomp(output p, x) and its kind: one component of a triple.
template <int kComp>
void opSetcomp(Vm& vm, const Instr& in) {
    const int p = in.args[0], x = in.args[kComp < 0 ? 2 : 1];
    vm.forActive([&](size_t i) {
        size_t k = vm.varying(p) ? i : 0;
        int c = kComp >= 0
                    ? kComp
                    : std::clamp(int(at(vm, in.args[1], vm.varying(in.args[1]) ? i : 0)), 0, 2);
        at(vm, p, k, c) = at(vm, x, vm.varying(x) ? i : 0);
    });
}

// setcomp(output matrix m, row, column, value).
void opSetcompMatrix(Vm& vm, const Instr& in) {
    const int m = in.args[0];
    vm.forActive([&](size_t i) {
        int r = std::clamp(int(at(vm, in.args[1], vm.varying(in.args[1]) ? i : 0)), 0, 3);
        int c = std::clamp(int(at(vm, in.args[2], vm.varying(in.args[2]) ? i : 0)), 0, 3);
        at(vm, m, vm.varying(m) ? i : 0, r * 4 + c) =
            at(vm, in.args[3], vm.varying(in.args[3]) ? i : 0);
    });
}

// translate(m, t), rotate(m, angle, axis), scale(m, s): m with that transformation applied
// before it, as the RI calls compose theirs with the current transformation (radians).
enum class MatrixOp { Translate, Rotate, Scale };
template <MatrixOp K>
void opMatrixCompose(Vm& vm, const Instr& in) {
    const int m = in.args[0];
    vm.forResult(in.dst, [&](size_t i) {
        glm::mat4 r = matrixAt(vm, m, vm.varying(m) ? i : 0);
        const int v = in.args.back();
        ShadeVec x = vec(vm, v, vm.varying(v) ? i : 0);
        if (K == MatrixOp::Translate) r = glm::translate(r, x);
        if (K == MatrixOp::Scale) r = glm::scale(r, x);
        if (K == MatrixOp::Rotate) {
            float angle = at(vm, in.args[1], vm.varying(in.args[1]) ? i : 0);
            if (glm::length(x) > 0) r = glm::rotate(r, angle, glm::normalize(x));
        }
        float* d = vm.data(in.dst) + i * vm.stride(in.dst);
        for (int k = 0; k < 16; ++k) d[k] = r[k / 4][k % 4];
    });
}

// ptlined(P0, P1, Q): the distance from Q to the segment P0 P1.
void opPtlined(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) {
        ShadeVec a = vec(vm, in.args[0], vm.varying(in.args[0]) ? i : 0);
        ShadeVec b = vec(vm, in.args[1], vm.varying(in.args[1]) ? i : 0);
        ShadeVec q = vec(vm, in.args[2], vm.varying(in.args[2]) ? i : 0);
        ShadeVec ab = b - a;
        float len2 = glm::dot(ab, ab);
        float t = len2 > 0 ? std::clamp(glm::dot(q - a, ab) / len2, 0.0f, 1.0f) : 0.0f;
        at(vm, in.dst, i) = glm::length(q - (a + t * ab));
    });
}

// rotate(Q, angle, P0, P1): Q turned by angle (radians) about the axis through P0 and P1.
void opRotatePoint(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) {
        ShadeVec q = vec(vm, in.args[0], vm.varying(in.args[0]) ? i : 0);
        float angle = at(vm, in.args[1], vm.varying(in.args[1]) ? i : 0);
        ShadeVec a = vec(vm, in.args[2], vm.varying(in.args[2]) ? i : 0);
        ShadeVec b = vec(vm, in.args[3], vm.varying(in.args[3]) ? i : 0);
        ShadeVec axis = b - a;
        float len = glm::length(axis);
        if (len == 0) {
            setVec(vm, in.dst, i, q);
            return;
        }
        axis /= len;
        ShadeVec v = q - a;
        // Rodrigues' rotation formula.
        ShadeVec r = v * std::cos(angle) + glm::cross(axis, v) * std::sin(angle) +
                     axis * glm::dot(axis, v) * (1 - std::cos(angle));
        setVec(vm, in.dst, i, a + r);
    });
}

// determinant(m); comp(m, row, col).
void opDeterminant(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) {
        at(vm, in.dst, i) =
            glm::determinant(matrixAt(vm, in.args[0], vm.varying(in.args[0]) ? i : 0));
    });
}
void opMatrixComp(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) {
        int r = std::clamp(int(at(vm, in.args[1], vm.varying(in.args[1]) ? i : 0)), 0, 3);
        int c = std::clamp(int(at(vm, in.args[2], vm.varying(in.args[2]) ? i : 0)), 0, 3);
        at(vm, in.dst, i) = at(vm, in.args[0], vm.varying(in.args[0]) ? i : 0, r * 4 + c);
    });
}

}  // namespace

void addMoreGeometryBuiltins(std::vector<Builtin>& out) {
    using A = Arg;
    out.push_back(
        {"fresnel", A::Void, {A::Point, A::Point, A::Float, A::Output, A::Output}, opFresnel});
    out.push_back({"fresnel",
                   A::Void,
                   {A::Point, A::Point, A::Float, A::Output, A::Output, A::Output, A::Output},
                   opFresnel});
    out.push_back({"setxcomp", A::Void, {A::Output, A::Float}, opSetcomp<0>});
    out.push_back({"setycomp", A::Void, {A::Output, A::Float}, opSetcomp<1>});
    out.push_back({"setzcomp", A::Void, {A::Output, A::Float}, opSetcomp<2>});
    out.push_back({"setcomp", A::Void, {A::Output, A::Float, A::Float}, opSetcomp<-1>});
    out.push_back({"setcomp", A::Void, {A::Output, A::Float, A::Float, A::Float}, opSetcompMatrix});
    out.push_back(
        {"translate", A::Matrix, {A::Matrix, A::Point}, opMatrixCompose<MatrixOp::Translate>});
    out.push_back(
        {"rotate", A::Matrix, {A::Matrix, A::Float, A::Point}, opMatrixCompose<MatrixOp::Rotate>});
    out.push_back({"scale", A::Matrix, {A::Matrix, A::Point}, opMatrixCompose<MatrixOp::Scale>});
    out.push_back({"ptlined", A::Float, {A::Point, A::Point, A::Point}, opPtlined});
    out.push_back({"rotate", A::Point, {A::Point, A::Float, A::Point, A::Point}, opRotatePoint});
    out.push_back({"determinant", A::Float, {A::Matrix}, opDeterminant});
    out.push_back({"comp", A::Float, {A::Matrix, A::Float, A::Float}, opMatrixComp});
}

}  // namespace reyes::sl
