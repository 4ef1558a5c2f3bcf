// The RenderMan Interface in C (c/ri.h) for DynamicLoad plug-ins: each procedure builds the
// request a RIB file would hold and hands it to the parser that runs the plug-in, so that
// declarations, validation, archives and diagnostics work exactly as for RIB. The value counts
// of parameter lists (which C does not carry) come from the declarations and the primitive's
// own arguments, as RISpec defines them.
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <deque>
#include <mutex>
#include <optional>

#include "c/ri.h"
#include "parser_impl.h"
#include "primvars.h"

namespace reyes {

namespace {

struct CallScope {
    RibParser::Impl* m;
    std::string name;
    SourceLoc loc;
    CallScope* outer;
};
thread_local CallScope* tlScope = nullptr;

// Names handed to plug-ins as tokens and handles live as long as the process.
const char* intern(const std::string& s) {
    static std::mutex mutex;
    static std::deque<std::string> names;
    std::lock_guard lock(mutex);
    for (const std::string& n : names)
        if (n == s) return n.c_str();
    names.push_back(s);
    return names.back().c_str();
}

const char* nextHandle(const char* kind) {
    static std::mutex mutex;
    static unsigned count = 0;
    unsigned n;
    {
        std::lock_guard lock(mutex);
        n = ++count;
    }
    return intern(std::string("__ri_") + kind + "_" + std::to_string(n));
}

// The scope calls deliver to; null (reported once per thread) outside a plug-in's Subdivide.
CallScope* scope(const char* request) {
    if (tlScope) return tlScope;
    runtimeWarningOnce(SourceLoc{}, std::string("Ri") + request +
                                        " called outside a procedural's Subdivide; Ri calls "
                                        "there are ignored");
    return nullptr;
}

// A request being built from C arguments.
struct Call {
    Request r;
    explicit Call(const char* name) { r.name = name; }
    Call& f(float v) {
        Arg a;
        a.kind = ArgKind::Float;
        a.f = v;
        r.args.push_back(std::move(a));
        return *this;
    }
    Call& i(int v) {
        Arg a;
        a.kind = ArgKind::Int;
        a.i = v;
        r.args.push_back(std::move(a));
        return *this;
    }
    Call& s(const char* v) {
        Arg a;
        a.kind = ArgKind::String;
        a.s = v ? v : "";
        r.args.push_back(std::move(a));
        return *this;
    }
    Call& floats(const float* v, long n, ArgKind kind = ArgKind::FloatArray) {
        Arg a;
        a.kind = kind;
        if (v && n > 0) a.floats.assign(v, v + n);
        r.args.push_back(std::move(a));
        return *this;
    }
    Call& ints(const int* v, long n) {
        Arg a;
        a.kind = ArgKind::IntArray;
        if (v && n > 0) a.ints.assign(v, v + n);
        r.args.push_back(std::move(a));
        return *this;
    }
    Call& strings(char* const* v, long n) {
        Arg a;
        a.kind = ArgKind::StringArray;
        for (long k = 0; v && k < n; ++k) a.strings.push_back(v[k] ? v[k] : "");
        r.args.push_back(std::move(a));
        return *this;
    }
    Call& matrix(const float m[4][4]) { return floats(&m[0][0], 16, ArgKind::Matrix); }
    Call& bound(const float* b) { return floats(b, 6, ArgKind::Bound); }
    Call& handle(const char* id) {
        Arg a;
        a.kind = ArgKind::Handle;
        a.s = id ? id : "";
        r.args.push_back(std::move(a));
        return *this;
    }
};

long sumOf(const int* v, long n) {
    long s = 0;
    for (long k = 0; v && k < n; ++k) s += v[k];
    return s;
}

void report(CallScope& sc, ErrorCode code, const std::string& message) {
    sc.m->diag.report(code, Severity::Error, sc.loc, message + " (in " + sc.name + ")");
}

// The vertex count a primitive's topology gives (what "P" must hold), or -1 for those without
// positions (quadrics, Blobby).
long topologyVertices(const Request& r) {
    const std::string& n = r.name;
    const auto& a = r.args;
    auto maxIndex = [](const std::vector<int>& v) {
        long m = -1;
        for (int x : v) m = std::max(m, long(x));
        return m + 1;
    };
    auto sumInts = [](const std::vector<int>& v) {
        long s = 0;
        for (int x : v) s += x;
        return s;
    };
    if (n == "GeneralPolygon") return sumInts(a[0].ints);
    if (n == "PointsPolygons") return maxIndex(a[1].ints);
    if (n == "PointsGeneralPolygons" || n == "SubdivisionMesh") return maxIndex(a[2].ints);
    if (n == "Patch") return a[0].s == "bicubic" ? 16 : 4;
    if (n == "PatchMesh") return long(a[1].i) * a[3].i;
    if (n == "NuPatch") return long(a[0].i) * a[5].i;
    if (n == "Curves") return sumInts(a[1].ints);
    return -1;
}

bool isPosition(std::string_view name) { return name == "P" || name == "Pw" || name == "Pz"; }

// Adds the parameter list and submits. `vertices` >= 0 gives Polygon's and Points' vertex
// count (RIB takes it from "P"; C passes it).
void submit(Call& c, RtInt n, RtToken tokens[], RtPointer values[], long vertices = -1,
            std::string_view ns = {}) {
    CallScope* sc = scope(c.r.name.c_str());
    if (!sc) return;
    RibParser::Impl& m = *sc->m;
    c.r.loc = sc->loc;
    Validator* v = m.validator();
    const int nColor = v ? v->colorSamples() : 3;
    const bool primitive = primitiveKind(c.r.name) == PrimitiveCheck::Checked;
    if (n > 0 && (!tokens || !values)) {
        report(*sc, ErrorCode::MissingData,
               "Ri" + c.r.name + ": " + std::to_string(n) + " parameters without tokens or values");
        return;
    }
    // Each token's declaration: inline, or declared (in the option's or attribute's namespace).
    std::vector<std::optional<Param>> decoded(size_t(std::max(0, n)));
    for (RtInt k = 0; k < n; ++k) {
        if (!tokens[k]) continue;
        std::string_view token(tokens[k]);
        Param p;
        if (isInlineDeclaration(token)) {
            std::string why;
            auto decl = parseTypeDecl(token, &p.name, &why);
            if (!decl) {
                report(*sc, ErrorCode::BadToken,
                       "Ri" + c.r.name + ": bad declaration \"" + std::string(token) + "\": " + why);
                continue;
            }
            p.decl = *decl;
            p.inlineDecl = true;
        } else {
            const TypeDecl* decl = m.decls.find(token, ns);
            if (!decl) {
                report(*sc, ErrorCode::BadToken,
                       "Ri" + c.r.name + ": parameter \"" + std::string(token) +
                           "\" is not declared (RiDeclare it or give it an inline "
                           "declaration); left out");
                continue;
            }
            p.name = std::string(token);
            p.decl = *decl;
        }
        if (!values[k]) {
            report(*sc, ErrorCode::MissingData,
                   "Ri" + c.r.name + ": parameter \"" + p.name + "\" has no values");
            continue;
        }
        decoded[size_t(k)] = std::move(p);
    }
    auto fill = [&](Param& p, RtPointer value, int64_t elements) {
        size_t count = size_t(std::max<int64_t>(0, elements)) * size_t(p.decl.elementSize(nColor));
        if (p.decl.type == ParamType::String) {
            char** s = static_cast<char**>(value);
            for (size_t e = 0; e < count; ++e) p.strings.push_back(s[e] ? s[e] : "");
        } else if (p.decl.type == ParamType::Integer) {
            const int* x = static_cast<const int*>(value);
            p.ints.assign(x, x + count);
        } else {
            const float* x = static_cast<const float*>(value);
            p.floats.assign(x, x + count);
        }
    };
    PrimvarCounts counts;
    if (primitive) {
        // Positions first, with as many points as the topology has; the other classes' counts
        // then follow from the primitive as for RIB.
        if (vertices < 0) vertices = topologyVertices(c.r);
        for (RtInt k = 0; k < n && vertices >= 0; ++k)
            if (decoded[size_t(k)] && isPosition(decoded[size_t(k)]->name)) {
                fill(*decoded[size_t(k)], values[k], vertices);
                c.r.params.items.push_back(std::move(*decoded[size_t(k)]));
                decoded[size_t(k)].reset();
            }
        std::string why;
        if (!primitiveCounts(c.r, v ? v->ustep() : 3, v ? v->vstep() : 3, counts, why)) {
            report(*sc, ErrorCode::Consistency, "Ri" + c.r.name + ": " + why);
            return;
        }
    }
    for (RtInt k = 0; k < n; ++k) {
        if (!decoded[size_t(k)]) continue;
        Param& p = *decoded[size_t(k)];
        fill(p, values[k], primitive ? counts.forClass(p.decl.storage) : 1);
        c.r.params.items.push_back(std::move(p));
    }
    m.process(c.r);
}

// Token/value pairs up to RI_NULL.
struct VarParams {
    std::vector<RtToken> tokens;
    std::vector<RtPointer> values;
    RtInt n() const { return RtInt(tokens.size()); }
    void read(va_list ap) {
        for (;;) {
            RtToken t = va_arg(ap, RtToken);
            if (!t) break;
            tokens.push_back(t);
            values.push_back(va_arg(ap, RtPointer));
        }
    }
};

// The V form of a vararg procedure: reads the pairs after `last`, then calls `v`.
#define REYES_VARARGS(last, call)        \
    VarParams vp_;                       \
    {                                    \
        va_list ap_;                     \
        va_start(ap_, last);             \
        vp_.read(ap_);                   \
        va_end(ap_);                     \
    }                                    \
    call

#define PARAMS_ vp_.n(), vp_.tokens.data(), vp_.values.data()

void simple(Call&& c) { submit(c, 0, nullptr, nullptr); }

const char* filterName(RtFilterFunc f) {
    if (f == RiBoxFilter) return "box";
    if (f == RiTriangleFilter) return "triangle";
    if (f == RiCatmullRomFilter) return "catmull-rom";
    if (f == RiSincFilter) return "sinc";
    return "gaussian";
}

// Basis matrices name themselves when they are the standard ones.
void basisArg(Call& c, RtBasis b) {
    Arg a;
    a.kind = ArgKind::Basis;
    const std::pair<const char*, RtFloat(*)[4]> named[] = {
        {"bezier", RiBezierBasis},       {"b-spline", RiBSplineBasis},
        {"catmull-rom", RiCatmullRomBasis}, {"hermite", RiHermiteBasis},
        {"power", RiPowerBasis}};
    for (const auto& [name, m] : named)
        if (std::memcmp(m, b, sizeof(RtBasis)) == 0) a.s = name;
    if (a.s.empty()) a.floats.assign(&b[0][0], &b[0][0] + 16);
    c.r.args.push_back(std::move(a));
}

}  // namespace

void withCallScope(RibParser::Impl& m, const std::string& name, const SourceLoc& from,
                   const std::function<void()>& calls) {
    CallScope s{&m, name, from, tlScope};
    tlScope = &s;
    struct Restore {
        CallScope* outer;
        ~Restore() { tlScope = outer; }
    } restore{s.outer};
    calls();
}

}  // namespace reyes

using namespace reyes;

extern "C" {

#define TOKEN(var, text) RtToken var = const_cast<char*>(text);
TOKEN(RI_FRAMEBUFFER, "framebuffer")
TOKEN(RI_FILE, "file")
TOKEN(RI_RGB, "rgb")
TOKEN(RI_RGBA, "rgba")
TOKEN(RI_RGBZ, "rgbz")
TOKEN(RI_RGBAZ, "rgbaz")
TOKEN(RI_A, "a")
TOKEN(RI_Z, "z")
TOKEN(RI_AZ, "az")
TOKEN(RI_PERSPECTIVE, "perspective")
TOKEN(RI_ORTHOGRAPHIC, "orthographic")
TOKEN(RI_HIDDEN, "hidden")
TOKEN(RI_PAINT, "paint")
TOKEN(RI_CONSTANT, "constant")
TOKEN(RI_SMOOTH, "smooth")
TOKEN(RI_FLATNESS, "flatness")
TOKEN(RI_FOV, "fov")
TOKEN(RI_AMBIENTLIGHT, "ambientlight")
TOKEN(RI_POINTLIGHT, "pointlight")
TOKEN(RI_DISTANTLIGHT, "distantlight")
TOKEN(RI_SPOTLIGHT, "spotlight")
TOKEN(RI_INTENSITY, "intensity")
TOKEN(RI_LIGHTCOLOR, "lightcolor")
TOKEN(RI_FROM, "from")
TOKEN(RI_TO, "to")
TOKEN(RI_CONEANGLE, "coneangle")
TOKEN(RI_CONEDELTAANGLE, "conedeltaangle")
TOKEN(RI_BEAMDISTRIBUTION, "beamdistribution")
TOKEN(RI_MATTE, "matte")
TOKEN(RI_METAL, "metal")
TOKEN(RI_SHINYMETAL, "shinymetal")
TOKEN(RI_PLASTIC, "plastic")
TOKEN(RI_PAINTEDPLASTIC, "paintedplastic")
TOKEN(RI_KA, "Ka")
TOKEN(RI_KD, "Kd")
TOKEN(RI_KS, "Ks")
TOKEN(RI_ROUGHNESS, "roughness")
TOKEN(RI_KR, "Kr")
TOKEN(RI_TEXTURENAME, "texturename")
TOKEN(RI_SPECULARCOLOR, "specularcolor")
TOKEN(RI_DEPTHCUE, "depthcue")
TOKEN(RI_FOG, "fog")
TOKEN(RI_BUMPY, "bumpy")
TOKEN(RI_MINDISTANCE, "mindistance")
TOKEN(RI_MAXDISTANCE, "maxdistance")
TOKEN(RI_BACKGROUND, "background")
TOKEN(RI_DISTANCE, "distance")
TOKEN(RI_AMPLITUDE, "amplitude")
TOKEN(RI_RASTER, "raster")
TOKEN(RI_SCREEN, "screen")
TOKEN(RI_CAMERA, "camera")
TOKEN(RI_WORLD, "world")
TOKEN(RI_OBJECT, "object")
TOKEN(RI_INSIDE, "inside")
TOKEN(RI_OUTSIDE, "outside")
TOKEN(RI_LH, "lh")
TOKEN(RI_RH, "rh")
TOKEN(RI_P, "P")
TOKEN(RI_PZ, "Pz")
TOKEN(RI_PW, "Pw")
TOKEN(RI_N, "N")
TOKEN(RI_NP, "Np")
TOKEN(RI_CS, "Cs")
TOKEN(RI_OS, "Os")
TOKEN(RI_S, "s")
TOKEN(RI_T, "t")
TOKEN(RI_ST, "st")
TOKEN(RI_BILINEAR, "bilinear")
TOKEN(RI_BICUBIC, "bicubic")
TOKEN(RI_LINEAR, "linear")
TOKEN(RI_CUBIC, "cubic")
TOKEN(RI_PRIMITIVE, "primitive")
TOKEN(RI_INTERSECTION, "intersection")
TOKEN(RI_UNION, "union")
TOKEN(RI_DIFFERENCE, "difference")
TOKEN(RI_PERIODIC, "periodic")
TOKEN(RI_NONPERIODIC, "nonperiodic")
TOKEN(RI_CLAMP, "clamp")
TOKEN(RI_BLACK, "black")
TOKEN(RI_IGNORE, "ignore")
TOKEN(RI_PRINT, "print")
TOKEN(RI_ABORT, "abort")
TOKEN(RI_HANDLER, "handler")
TOKEN(RI_ORIGIN, "origin")
TOKEN(RI_IDENTIFIER, "identifier")
TOKEN(RI_NAME, "name")
TOKEN(RI_WIDTH, "width")
TOKEN(RI_CONSTANTWIDTH, "constantwidth")
TOKEN(RI_CATMULLCLARK, "catmull-clark")
TOKEN(RI_HOLE, "hole")
TOKEN(RI_CREASE, "crease")
TOKEN(RI_CORNER, "corner")
TOKEN(RI_INTERPOLATEBOUNDARY, "interpolateboundary")
TOKEN(RI_FACEVARYINGINTERPOLATEBOUNDARY, "facevaryinginterpolateboundary")
#undef TOKEN

// RISpec 3.2 §5.5 basis matrices.
RtBasis RiBezierBasis = {{-1, 3, -3, 1}, {3, -6, 3, 0}, {-3, 3, 0, 0}, {1, 0, 0, 0}};
RtBasis RiBSplineBasis = {{-1.0f / 6, 3.0f / 6, -3.0f / 6, 1.0f / 6},
                          {3.0f / 6, -6.0f / 6, 3.0f / 6, 0},
                          {-3.0f / 6, 0, 3.0f / 6, 0},
                          {1.0f / 6, 4.0f / 6, 1.0f / 6, 0}};
RtBasis RiCatmullRomBasis = {{-0.5f, 1.5f, -1.5f, 0.5f},
                             {1, -2.5f, 2, -0.5f},
                             {-0.5f, 0, 0.5f, 0},
                             {0, 1, 0, 0}};
RtBasis RiHermiteBasis = {{2, 1, -2, 1}, {-3, -2, 3, -1}, {0, 1, 0, 0}, {1, 0, 0, 0}};
RtBasis RiPowerBasis = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};

RtInt RiLastError = 0;

// --- Declarations and structure ---

RtToken RiDeclare(char* name, char* declaration) {
    if (!name) return RI_NULL;
    simple(std::move(Call("Declare").s(name).s(declaration)));
    return const_cast<char*>(intern(name));
}

RtContextHandle RiGetContext(void) { return tlScope; }
RtVoid RiContext(RtContextHandle) {}
RtVoid RiBegin(RtToken) {
    if (CallScope* sc = scope("Begin"))
        report(*sc, ErrorCode::IllState, "RiBegin: a plug-in renders into the scene it is in");
}
RtVoid RiEnd(void) {
    if (CallScope* sc = scope("End"))
        report(*sc, ErrorCode::IllState, "RiEnd: a plug-in renders into the scene it is in");
}
RtVoid RiFrameBegin(RtInt frame) { simple(std::move(Call("FrameBegin").i(frame))); }
RtVoid RiFrameEnd(void) { simple(Call("FrameEnd")); }
RtVoid RiWorldBegin(void) { simple(Call("WorldBegin")); }
RtVoid RiWorldEnd(void) { simple(Call("WorldEnd")); }

// --- Options (rejected inside a world block by the validator, as RIB's would be) ---

RtVoid RiFormat(RtInt xres, RtInt yres, RtFloat aspect) {
    simple(std::move(Call("Format").i(xres).i(yres).f(aspect)));
}
RtVoid RiFrameAspectRatio(RtFloat aspect) { simple(std::move(Call("FrameAspectRatio").f(aspect))); }
RtVoid RiScreenWindow(RtFloat l, RtFloat r, RtFloat b, RtFloat t) {
    simple(std::move(Call("ScreenWindow").f(l).f(r).f(b).f(t)));
}
RtVoid RiCropWindow(RtFloat x0, RtFloat x1, RtFloat y0, RtFloat y1) {
    simple(std::move(Call("CropWindow").f(x0).f(x1).f(y0).f(y1)));
}
RtVoid RiProjectionV(RtToken name, RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("Projection");
    submit(c.s(name), n, tokens, values);
}
RtVoid RiProjection(RtToken name, ...) { REYES_VARARGS(name, RiProjectionV(name, PARAMS_)); }
RtVoid RiClipping(RtFloat hither, RtFloat yon) {
    simple(std::move(Call("Clipping").f(hither).f(yon)));
}
RtVoid RiClippingPlane(RtFloat x, RtFloat y, RtFloat z, RtFloat nx, RtFloat ny, RtFloat nz) {
    simple(std::move(Call("ClippingPlane").f(x).f(y).f(z).f(nx).f(ny).f(nz)));
}
RtVoid RiDepthOfField(RtFloat fstop, RtFloat focallength, RtFloat focaldistance) {
    simple(std::move(Call("DepthOfField").f(fstop).f(focallength).f(focaldistance)));
}
RtVoid RiShutter(RtFloat open, RtFloat close) {
    simple(std::move(Call("Shutter").f(open).f(close)));
}
RtVoid RiPixelVariance(RtFloat v) { simple(std::move(Call("PixelVariance").f(v))); }
RtVoid RiPixelSamples(RtFloat xs, RtFloat ys) {
    simple(std::move(Call("PixelSamples").f(xs).f(ys)));
}
RtVoid RiPixelFilter(RtFilterFunc filter, RtFloat xwidth, RtFloat ywidth) {
    simple(std::move(Call("PixelFilter").s(filterName(filter)).f(xwidth).f(ywidth)));
}
RtVoid RiExposure(RtFloat gain, RtFloat gamma) {
    simple(std::move(Call("Exposure").f(gain).f(gamma)));
}
RtVoid RiImagerV(RtToken name, RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("Imager");
    submit(c.s(name), n, tokens, values);
}
RtVoid RiImager(RtToken name, ...) { REYES_VARARGS(name, RiImagerV(name, PARAMS_)); }
RtVoid RiQuantize(RtToken type, RtInt one, RtInt min, RtInt max, RtFloat ampl) {
    simple(std::move(Call("Quantize").s(type).i(one).i(min).i(max).f(ampl)));
}
RtVoid RiDisplayV(char* name, RtToken type, RtToken mode, RtInt n, RtToken tokens[],
                  RtPointer values[]) {
    Call c("Display");
    submit(c.s(name).s(type).s(mode), n, tokens, values);
}
RtVoid RiDisplay(char* name, RtToken type, RtToken mode, ...) {
    REYES_VARARGS(mode, RiDisplayV(name, type, mode, PARAMS_));
}
RtVoid RiDisplayChannelV(RtToken channel, RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("DisplayChannel");
    submit(c.s(channel), n, tokens, values);
}
RtVoid RiDisplayChannel(RtToken channel, ...) {
    REYES_VARARGS(channel, RiDisplayChannelV(channel, PARAMS_));
}

// RISpec 3.2 §4.1.1 filters.
RtFloat RiGaussianFilter(RtFloat x, RtFloat y, RtFloat xwidth, RtFloat ywidth) {
    x *= 2.0f / xwidth;
    y *= 2.0f / ywidth;
    return std::exp(-2.0f * (x * x + y * y));
}
RtFloat RiBoxFilter(RtFloat, RtFloat, RtFloat, RtFloat) { return 1.0f; }
RtFloat RiTriangleFilter(RtFloat x, RtFloat y, RtFloat xwidth, RtFloat ywidth) {
    float hx = xwidth * 0.5f, hy = ywidth * 0.5f;
    return std::max(0.0f, (hx - std::fabs(x)) / hx) * std::max(0.0f, (hy - std::fabs(y)) / hy);
}
RtFloat RiCatmullRomFilter(RtFloat x, RtFloat y, RtFloat, RtFloat) {
    float r2 = x * x + y * y, r = std::sqrt(r2);
    if (r >= 2) return 0;
    if (r < 1) return 3 * r * r2 - 5 * r2 + 2;
    return -r * r2 + 5 * r2 - 8 * r + 4;
}
RtFloat RiSincFilter(RtFloat x, RtFloat y, RtFloat, RtFloat) {
    const float pi = 3.14159265358979f;
    auto sinc = [&](float v) { return v == 0 ? 1.0f : std::sin(pi * v) / (pi * v); };
    return sinc(x) * sinc(y);
}
RtVoid RiHiderV(RtToken type, RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("Hider");
    submit(c.s(type), n, tokens, values, -1, "hider");
}
RtVoid RiHider(RtToken type, ...) { REYES_VARARGS(type, RiHiderV(type, PARAMS_)); }
RtVoid RiColorSamples(RtInt n, RtFloat nRGB[], RtFloat RGBn[]) {
    simple(std::move(Call("ColorSamples").floats(nRGB, 3L * n).floats(RGBn, 3L * n)));
}
RtVoid RiRelativeDetail(RtFloat d) { simple(std::move(Call("RelativeDetail").f(d))); }
RtVoid RiOptionV(RtToken name, RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("Option");
    submit(c.s(name), n, tokens, values, -1, name ? name : "");
}
RtVoid RiOption(RtToken name, ...) { REYES_VARARGS(name, RiOptionV(name, PARAMS_)); }

// --- Attributes ---

static long colorSize() {
    CallScope* sc = tlScope;
    Validator* v = sc ? sc->m->validator() : nullptr;
    return v ? v->colorSamples() : 3;
}

RtVoid RiAttributeBegin(void) { simple(Call("AttributeBegin")); }
RtVoid RiAttributeEnd(void) { simple(Call("AttributeEnd")); }
RtVoid RiColor(RtColor color) { simple(std::move(Call("Color").floats(color, colorSize()))); }
RtVoid RiOpacity(RtColor color) { simple(std::move(Call("Opacity").floats(color, colorSize()))); }
RtVoid RiTextureCoordinates(RtFloat s1, RtFloat t1, RtFloat s2, RtFloat t2, RtFloat s3,
                            RtFloat t3, RtFloat s4, RtFloat t4) {
    simple(std::move(Call("TextureCoordinates").f(s1).f(t1).f(s2).f(t2).f(s3).f(t3).f(s4).f(t4)));
}
RtLightHandle RiLightSourceV(RtToken name, RtInt n, RtToken tokens[], RtPointer values[]) {
    const char* handle = nextHandle("light");
    Call c("LightSource");
    submit(c.s(name).handle(handle), n, tokens, values);
    return const_cast<char*>(handle);
}
RtLightHandle RiLightSource(RtToken name, ...) {
    REYES_VARARGS(name, return RiLightSourceV(name, PARAMS_));
}
RtLightHandle RiAreaLightSourceV(RtToken name, RtInt n, RtToken tokens[], RtPointer values[]) {
    const char* handle = nextHandle("light");
    Call c("AreaLightSource");
    submit(c.s(name).handle(handle), n, tokens, values);
    return const_cast<char*>(handle);
}
RtLightHandle RiAreaLightSource(RtToken name, ...) {
    REYES_VARARGS(name, return RiAreaLightSourceV(name, PARAMS_));
}
RtVoid RiIlluminate(RtLightHandle light, RtBoolean onoff) {
    simple(std::move(Call("Illuminate").handle(static_cast<const char*>(light)).i(onoff)));
}

#define SHADER_CALL(Name)                                                              \
    RtVoid Ri##Name##V(RtToken name, RtInt n, RtToken tokens[], RtPointer values[]) {  \
        Call c(#Name);                                                                 \
        submit(c.s(name), n, tokens, values);                                          \
    }                                                                                  \
    RtVoid Ri##Name(RtToken name, ...) { REYES_VARARGS(name, Ri##Name##V(name, PARAMS_)); }
SHADER_CALL(Surface)
SHADER_CALL(Displacement)
SHADER_CALL(Atmosphere)
SHADER_CALL(Interior)
SHADER_CALL(Exterior)
SHADER_CALL(Deformation)
#undef SHADER_CALL

RtVoid RiShadingRate(RtFloat size) { simple(std::move(Call("ShadingRate").f(size))); }
RtVoid RiShadingInterpolation(RtToken type) {
    simple(std::move(Call("ShadingInterpolation").s(type)));
}
RtVoid RiMatte(RtBoolean onoff) { simple(std::move(Call("Matte").i(onoff))); }
RtVoid RiBound(RtBound bound) { simple(std::move(Call("Bound").bound(bound))); }
RtVoid RiDetail(RtBound bound) { simple(std::move(Call("Detail").bound(bound))); }
RtVoid RiDetailRange(RtFloat minvis, RtFloat lowtran, RtFloat uptran, RtFloat maxvis) {
    simple(std::move(Call("DetailRange").f(minvis).f(lowtran).f(uptran).f(maxvis)));
}
RtVoid RiGeometricApproximation(RtToken type, RtFloat value) {
    simple(std::move(Call("GeometricApproximation").s(type).f(value)));
}
RtVoid RiOrientation(RtToken o) { simple(std::move(Call("Orientation").s(o))); }
RtVoid RiReverseOrientation(void) { simple(Call("ReverseOrientation")); }
RtVoid RiSides(RtInt n) { simple(std::move(Call("Sides").i(n))); }
RtVoid RiAttributeV(RtToken name, RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("Attribute");
    submit(c.s(name), n, tokens, values, -1, name ? name : "");
}
RtVoid RiAttribute(RtToken name, ...) { REYES_VARARGS(name, RiAttributeV(name, PARAMS_)); }

// --- Transformations ---

RtVoid RiIdentity(void) { simple(Call("Identity")); }
RtVoid RiTransform(RtMatrix m) { simple(std::move(Call("Transform").matrix(m))); }
RtVoid RiConcatTransform(RtMatrix m) { simple(std::move(Call("ConcatTransform").matrix(m))); }
RtVoid RiPerspective(RtFloat fov) { simple(std::move(Call("Perspective").f(fov))); }
RtVoid RiTranslate(RtFloat dx, RtFloat dy, RtFloat dz) {
    simple(std::move(Call("Translate").f(dx).f(dy).f(dz)));
}
RtVoid RiRotate(RtFloat angle, RtFloat dx, RtFloat dy, RtFloat dz) {
    simple(std::move(Call("Rotate").f(angle).f(dx).f(dy).f(dz)));
}
RtVoid RiScale(RtFloat sx, RtFloat sy, RtFloat sz) {
    simple(std::move(Call("Scale").f(sx).f(sy).f(sz)));
}
RtVoid RiSkew(RtFloat angle, RtFloat dx1, RtFloat dy1, RtFloat dz1, RtFloat dx2, RtFloat dy2,
              RtFloat dz2) {
    simple(std::move(Call("Skew").f(angle).f(dx1).f(dy1).f(dz1).f(dx2).f(dy2).f(dz2)));
}
RtVoid RiCoordinateSystem(RtToken space) { simple(std::move(Call("CoordinateSystem").s(space))); }
RtVoid RiScopedCoordinateSystem(RtToken space) {
    simple(std::move(Call("ScopedCoordinateSystem").s(space)));
}
RtVoid RiCoordSysTransform(RtToken space) {
    simple(std::move(Call("CoordSysTransform").s(space)));
}
RtPoint* RiTransformPoints(RtToken, RtToken, RtInt, RtPoint[]) {
    // RISpec: NULL when the transformation cannot be done. The scene's spaces live in the
    // renderer, which plug-ins do not query yet.
    if (CallScope* sc = scope("TransformPoints"))
        sc->m->diag.report(ErrorCode::Unimplement, Severity::Warning, sc->loc,
                           "RiTransformPoints: not available to plug-ins; returns NULL");
    return nullptr;
}
RtVoid RiTransformBegin(void) { simple(Call("TransformBegin")); }
RtVoid RiTransformEnd(void) { simple(Call("TransformEnd")); }

// --- Geometric primitives ---

RtVoid RiPolygonV(RtInt nvertices, RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("Polygon");
    submit(c, n, tokens, values, std::max(0, nvertices));
}
RtVoid RiPolygon(RtInt nvertices, ...) {
    REYES_VARARGS(nvertices, RiPolygonV(nvertices, PARAMS_));
}
RtVoid RiGeneralPolygonV(RtInt nloops, RtInt nverts[], RtInt n, RtToken tokens[],
                         RtPointer values[]) {
    Call c("GeneralPolygon");
    submit(c.ints(nverts, nloops), n, tokens, values);
}
RtVoid RiGeneralPolygon(RtInt nloops, RtInt nverts[], ...) {
    REYES_VARARGS(nverts, RiGeneralPolygonV(nloops, nverts, PARAMS_));
}
RtVoid RiPointsPolygonsV(RtInt npolys, RtInt nverts[], RtInt verts[], RtInt n, RtToken tokens[],
                         RtPointer values[]) {
    Call c("PointsPolygons");
    submit(c.ints(nverts, npolys).ints(verts, sumOf(nverts, npolys)), n, tokens, values);
}
RtVoid RiPointsPolygons(RtInt npolys, RtInt nverts[], RtInt verts[], ...) {
    REYES_VARARGS(verts, RiPointsPolygonsV(npolys, nverts, verts, PARAMS_));
}
RtVoid RiPointsGeneralPolygonsV(RtInt npolys, RtInt nloops[], RtInt nverts[], RtInt verts[],
                                RtInt n, RtToken tokens[], RtPointer values[]) {
    long loops = sumOf(nloops, npolys);
    Call c("PointsGeneralPolygons");
    submit(c.ints(nloops, npolys).ints(nverts, loops).ints(verts, sumOf(nverts, loops)), n,
           tokens, values);
}
RtVoid RiPointsGeneralPolygons(RtInt npolys, RtInt nloops[], RtInt nverts[], RtInt verts[], ...) {
    REYES_VARARGS(verts, RiPointsGeneralPolygonsV(npolys, nloops, nverts, verts, PARAMS_));
}
RtVoid RiBasis(RtBasis ubasis, RtInt ustep, RtBasis vbasis, RtInt vstep) {
    Call c("Basis");
    basisArg(c, ubasis);
    c.i(ustep);
    basisArg(c, vbasis);
    c.i(vstep);
    simple(std::move(c));
}
RtVoid RiPatchV(RtToken type, RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("Patch");
    submit(c.s(type), n, tokens, values);
}
RtVoid RiPatch(RtToken type, ...) { REYES_VARARGS(type, RiPatchV(type, PARAMS_)); }
RtVoid RiPatchMeshV(RtToken type, RtInt nu, RtToken uwrap, RtInt nv, RtToken vwrap, RtInt n,
                    RtToken tokens[], RtPointer values[]) {
    Call c("PatchMesh");
    submit(c.s(type).i(nu).s(uwrap).i(nv).s(vwrap), n, tokens, values);
}
RtVoid RiPatchMesh(RtToken type, RtInt nu, RtToken uwrap, RtInt nv, RtToken vwrap, ...) {
    REYES_VARARGS(vwrap, RiPatchMeshV(type, nu, uwrap, nv, vwrap, PARAMS_));
}
RtVoid RiNuPatchV(RtInt nu, RtInt uorder, RtFloat uknot[], RtFloat umin, RtFloat umax, RtInt nv,
                  RtInt vorder, RtFloat vknot[], RtFloat vmin, RtFloat vmax, RtInt n,
                  RtToken tokens[], RtPointer values[]) {
    Call c("NuPatch");
    c.i(nu).i(uorder).floats(uknot, long(nu) + uorder).f(umin).f(umax);
    c.i(nv).i(vorder).floats(vknot, long(nv) + vorder).f(vmin).f(vmax);
    submit(c, n, tokens, values);
}
RtVoid RiNuPatch(RtInt nu, RtInt uorder, RtFloat uknot[], RtFloat umin, RtFloat umax, RtInt nv,
                 RtInt vorder, RtFloat vknot[], RtFloat vmin, RtFloat vmax, ...) {
    REYES_VARARGS(vmax, RiNuPatchV(nu, uorder, uknot, umin, umax, nv, vorder, vknot, vmin, vmax,
                                   PARAMS_));
}
RtVoid RiTrimCurve(RtInt nloops, RtInt ncurves[], RtInt order[], RtFloat knot[], RtFloat min[],
                   RtFloat max[], RtInt n[], RtFloat u[], RtFloat v[], RtFloat w[]) {
    long curves = sumOf(ncurves, nloops), knots = 0, points = sumOf(n, curves);
    for (long k = 0; n && order && k < curves; ++k) knots += long(n[k]) + order[k];
    Call c("TrimCurve");
    c.ints(ncurves, nloops).ints(order, curves).floats(knot, knots).floats(min, curves);
    c.floats(max, curves).ints(n, curves).floats(u, points).floats(v, points).floats(w, points);
    simple(std::move(c));
}
RtVoid RiSubdivisionMeshV(RtToken scheme, RtInt nfaces, RtInt nvertices[], RtInt vertices[],
                          RtInt ntags, RtToken tags[], RtInt nargs[], RtInt intargs[],
                          RtFloat floatargs[], RtInt n, RtToken tokens[], RtPointer values[]) {
    long ni = 0, nf = 0;
    for (long k = 0; nargs && k < ntags; ++k) {
        ni += nargs[2 * k];
        nf += nargs[2 * k + 1];
    }
    Call c("SubdivisionMesh");
    c.s(scheme).ints(nvertices, nfaces).ints(vertices, sumOf(nvertices, nfaces));
    c.strings(tags, ntags).ints(nargs, 2L * ntags).ints(intargs, ni).floats(floatargs, nf);
    submit(c, n, tokens, values);
}
RtVoid RiSubdivisionMesh(RtToken scheme, RtInt nfaces, RtInt nvertices[], RtInt vertices[],
                         RtInt ntags, RtToken tags[], RtInt nargs[], RtInt intargs[],
                         RtFloat floatargs[], ...) {
    REYES_VARARGS(floatargs, RiSubdivisionMeshV(scheme, nfaces, nvertices, vertices, ntags, tags,
                                                nargs, intargs, floatargs, PARAMS_));
}

#define QUADRIC4(Name, A, B, C, D)                                                           \
    RtVoid Ri##Name##V(RtFloat A, RtFloat B, RtFloat C, RtFloat D, RtInt n, RtToken tokens[], \
                       RtPointer values[]) {                                                 \
        Call c(#Name);                                                                       \
        submit(c.f(A).f(B).f(C).f(D), n, tokens, values);                                   \
    }                                                                                        \
    RtVoid Ri##Name(RtFloat A, RtFloat B, RtFloat C, RtFloat D, ...) {                       \
        REYES_VARARGS(D, Ri##Name##V(A, B, C, D, PARAMS_));                                  \
    }
#define QUADRIC3(Name, A, B, C)                                                                 \
    RtVoid Ri##Name##V(RtFloat A, RtFloat B, RtFloat C, RtInt n, RtToken tokens[],              \
                       RtPointer values[]) {                                                    \
        Call c(#Name);                                                                          \
        submit(c.f(A).f(B).f(C), n, tokens, values);                                           \
    }                                                                                           \
    RtVoid Ri##Name(RtFloat A, RtFloat B, RtFloat C, ...) {                                     \
        REYES_VARARGS(C, Ri##Name##V(A, B, C, PARAMS_));                                        \
    }
QUADRIC4(Sphere, radius, zmin, zmax, thetamax)
QUADRIC4(Cylinder, radius, zmin, zmax, thetamax)
QUADRIC4(Paraboloid, rmax, zmin, zmax, thetamax)
QUADRIC3(Cone, height, radius, thetamax)
QUADRIC3(Disk, height, radius, thetamax)
#undef QUADRIC4
#undef QUADRIC3

RtVoid RiHyperboloidV(RtPoint p1, RtPoint p2, RtFloat thetamax, RtInt n, RtToken tokens[],
                      RtPointer values[]) {
    Call c("Hyperboloid");
    submit(c.f(p1[0]).f(p1[1]).f(p1[2]).f(p2[0]).f(p2[1]).f(p2[2]).f(thetamax), n, tokens, values);
}
RtVoid RiHyperboloid(RtPoint p1, RtPoint p2, RtFloat thetamax, ...) {
    REYES_VARARGS(thetamax, RiHyperboloidV(p1, p2, thetamax, PARAMS_));
}
RtVoid RiTorusV(RtFloat majorradius, RtFloat minorradius, RtFloat phimin, RtFloat phimax,
                RtFloat thetamax, RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("Torus");
    submit(c.f(majorradius).f(minorradius).f(phimin).f(phimax).f(thetamax), n, tokens, values);
}
RtVoid RiTorus(RtFloat majorradius, RtFloat minorradius, RtFloat phimin, RtFloat phimax,
               RtFloat thetamax, ...) {
    REYES_VARARGS(thetamax,
                  RiTorusV(majorradius, minorradius, phimin, phimax, thetamax, PARAMS_));
}
RtVoid RiPointsV(RtInt npoints, RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("Points");
    submit(c, n, tokens, values, std::max(0, npoints));
}
RtVoid RiPoints(RtInt npoints, ...) { REYES_VARARGS(npoints, RiPointsV(npoints, PARAMS_)); }
RtVoid RiCurvesV(RtToken type, RtInt ncurves, RtInt nvertices[], RtToken wrap, RtInt n,
                 RtToken tokens[], RtPointer values[]) {
    Call c("Curves");
    submit(c.s(type).ints(nvertices, ncurves).s(wrap), n, tokens, values);
}
RtVoid RiCurves(RtToken type, RtInt ncurves, RtInt nvertices[], RtToken wrap, ...) {
    REYES_VARARGS(wrap, RiCurvesV(type, ncurves, nvertices, wrap, PARAMS_));
}
RtVoid RiBlobbyV(RtInt nleaf, RtInt ncode, RtInt code[], RtInt nflt, RtFloat flt[], RtInt nstr,
                 RtToken str[], RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("Blobby");
    submit(c.i(nleaf).ints(code, ncode).floats(flt, nflt).strings(str, nstr), n, tokens, values);
}
RtVoid RiBlobby(RtInt nleaf, RtInt ncode, RtInt code[], RtInt nflt, RtFloat flt[], RtInt nstr,
                RtToken str[], ...) {
    REYES_VARARGS(str, RiBlobbyV(nleaf, ncode, code, nflt, flt, nstr, str, PARAMS_));
}

RtVoid RiProcDelayedReadArchive(RtPointer, RtFloat) {}
RtVoid RiProcRunProgram(RtPointer, RtFloat) {}
RtVoid RiProcDynamicLoad(RtPointer, RtFloat) {}
RtVoid RiProcFree(RtPointer data) { std::free(data); }

RtVoid RiProcedural(RtPointer data, RtBound bound, RtProcSubdivFunc subdivfunc,
                    RtProcFreeFunc freefunc) {
    CallScope* sc = scope("Procedural");
    if (!sc) return;
    if (!bound || !subdivfunc) {
        report(*sc, ErrorCode::MissingData, "RiProcedural: no bound or no subdivide function");
        return;
    }
    // The standard procedurals are requests like RIB's: their strings are copied, so the
    // data may be freed at once.
    const char* builtin = subdivfunc == RiProcDelayedReadArchive ? "DelayedReadArchive"
                          : subdivfunc == RiProcRunProgram      ? "RunProgram"
                          : subdivfunc == RiProcDynamicLoad     ? "DynamicLoad"
                                                                : nullptr;
    if (builtin) {
        long strings = subdivfunc == RiProcDelayedReadArchive ? 1 : 2;
        Call c("Procedural");
        submit(c.s(builtin).strings(static_cast<char**>(data), data ? strings : 0).bound(bound),
               0, nullptr, nullptr);
        if (freefunc) freefunc(data);
        return;
    }
    auto procedural = std::make_shared<ProceduralFunction>();
    procedural->data = data;
    procedural->subdivide = subdivfunc;
    procedural->free = freefunc;
    RibParser::Impl& m = *sc->m;
    if (m.validator() && m.validator()->inMotion()) {
        report(*sc, ErrorCode::BadMotion, "RiProcedural: not allowed in a motion block");
        return;
    }
    BoundBox b;
    std::copy(bound, bound + 6, b.begin());
    Ri& target = *m.sinks.back().target;
    target.setLocation(sc->loc);
    target.ProceduralCallback(std::move(procedural), b);
}

RtVoid RiGeometryV(RtToken type, RtInt n, RtToken tokens[], RtPointer values[]) {
    Call c("Geometry");
    submit(c.s(type), n, tokens, values);
}
RtVoid RiGeometry(RtToken type, ...) { REYES_VARARGS(type, RiGeometryV(type, PARAMS_)); }
RtVoid RiSolidBegin(RtToken operation) { simple(std::move(Call("SolidBegin").s(operation))); }
RtVoid RiSolidEnd(void) { simple(Call("SolidEnd")); }
RtObjectHandle RiObjectBegin(void) {
    const char* handle = nextHandle("object");
    simple(std::move(Call("ObjectBegin").handle(handle)));
    return const_cast<char*>(handle);
}
RtVoid RiObjectEnd(void) { simple(Call("ObjectEnd")); }
RtVoid RiObjectInstance(RtObjectHandle handle) {
    simple(std::move(Call("ObjectInstance").handle(static_cast<const char*>(handle))));
}
RtVoid RiMotionBeginV(RtInt n, RtFloat times[]) {
    simple(std::move(Call("MotionBegin").floats(times, n)));
}
RtVoid RiMotionBegin(RtInt n, ...) {
    std::vector<RtFloat> times;
    va_list ap;
    va_start(ap, n);
    for (RtInt k = 0; k < n; ++k) times.push_back(RtFloat(va_arg(ap, double)));
    va_end(ap);
    RiMotionBeginV(n, times.data());
}
RtVoid RiMotionEnd(void) { simple(Call("MotionEnd")); }

// --- Errors and archives ---

RtVoid RiErrorIgnore(RtInt, RtInt, char*) {}
RtVoid RiErrorPrint(RtInt, RtInt, char* message) {
    std::fprintf(stderr, "%s\n", message ? message : "");
}
RtVoid RiErrorAbort(RtInt code, RtInt severity, char* message) {
    RiErrorPrint(code, severity, message);
}
RtVoid RiErrorHandler(RtErrorHandler handler) {
    const char* name = handler == RiErrorIgnore ? "ignore"
                       : handler == RiErrorAbort ? "abort"
                                                 : "print";
    if (handler && handler != RiErrorIgnore && handler != RiErrorAbort &&
        handler != RiErrorPrint) {
        if (CallScope* sc = scope("ErrorHandler"))
            sc->m->diag.report(ErrorCode::Unimplement, Severity::Warning, sc->loc,
                               "RiErrorHandler: a plug-in's own handler is not called; "
                               "errors are printed");
    }
    simple(std::move(Call("ErrorHandler").s(name)));
}
RtVoid RiArchiveRecord(RtToken type, char* format, ...) {
    char buf[4096];
    va_list ap;
    va_start(ap, format);
    std::vsnprintf(buf, sizeof buf, format ? format : "", ap);
    va_end(ap);
    simple(std::move(Call("ArchiveRecord").s(type).s(buf)));
}
RtVoid RiReadArchiveV(RtToken name, RtArchiveCallback, RtInt n, RtToken tokens[],
                      RtPointer values[]) {
    Call c("ReadArchive");
    submit(c.s(name), n, tokens, values);
}
RtVoid RiReadArchive(RtToken name, RtArchiveCallback callback, ...) {
    REYES_VARARGS(callback, RiReadArchiveV(name, callback, PARAMS_));
}

}  // extern "C"
