// SceneBuilder's options (RISpec 3.2 §4.1) and attributes (§4.2): the requests that set
// state and make nothing.
#include <algorithm>
#include <cmath>
#include <set>

#include "reyes/geometry/nurbs.h"
#include "reyes/scene.h"
#include "reyes/scene_state.h"
#include "reyes/search_path.h"

namespace reyes {

namespace {

// Option and Attribute names this renderer reads ("ns:*": all of a namespace; "user" is the
// shaders' and the conditionals'). Others (other renderers' settings, exporters' own) are
// reported once each and ignored.
const std::set<std::string> kUsedOptions = {"limits:bucketsize",
                                            "limits:gridsize",
                                            "limits:eyesplits",
                                            "searchpath:shader",
                                            "searchpath:texture",
                                            "searchpath:procedural",
                                            "searchpath:archive",
                                            "trace:maxdepth",
                                            "icache:*",
                                            "user:*",
                                            "photon:emit",
                                            "photon:maxdiffusedepth",
                                            "photon:maxspeculardepth"};
// "cull" is accepted as it is: culling backfacing (with Sides 1) and hidden surfaces is what
// this renderer does anyway.
const std::set<std::string> kUsedAttributes = {"identifier:*",
                                               "displacementbound:sphere",
                                               "displacementbound:coordinatesystem",
                                               "bound:displacement",
                                               "visibility:camera",
                                               "visibility:trace",
                                               "visibility:transmission",
                                               "visibility:diffuse",
                                               "visibility:specular",
                                               "visibility:photon",
                                               "cull:backfacing",
                                               "cull:hidden",
                                               "trace:tessellation",
                                               "trace:offset",
                                               "trace:bias",
                                               "trimcurve:sense",
                                               "irradiance:emission",
                                               "photon:globalmap",
                                               "photon:causticmap",
                                               "photon:shadingmodel",
                                               "photon:estimator",
                                               "user:*"};

bool used(const std::set<std::string>& names, const std::string& ns, const std::string& name) {
    return names.count(ns + ":*") > 0 || names.count(ns + ":" + name) > 0;
}

}  // namespace

// Options -----------------------------------------------------------------------------------

void SceneBuilder::Format(int xres, int yres, float pixelAspect) {
    s_->options.xres = xres;
    s_->options.yres = yres;
    s_->options.pixelAspect = pixelAspect > 0 ? pixelAspect : 1.0f;
}

void SceneBuilder::FrameAspectRatio(float aspect) {
    s_->options.frameAspect = aspect;
}

void SceneBuilder::ScreenWindow(float l, float r, float b, float t) {
    s_->options.screenWindowSet = true;
    float* w = s_->options.screenWindow;
    w[0] = l;
    w[1] = r;
    w[2] = b;
    w[3] = t;
}

void SceneBuilder::CropWindow(float x0, float x1, float y0, float y1) {
    float* c = s_->options.crop;
    c[0] = x0;
    c[1] = x1;
    c[2] = y0;
    c[3] = y1;
}

void SceneBuilder::Projection(const std::string& name, ParamList& params) {
    if (name == "perspective") {
        s_->options.projection = ProjectionType::Perspective;
        s_->options.fov = params.getFloat("fov", 90.0f);
    } else if (name == "orthographic") {
        s_->options.projection = ProjectionType::Orthographic;
    } else {
        diag_.report(ErrorCode::BadToken, Severity::Error, location(),
                     "Projection: unknown projection \"" + name +
                         "\" (expected \"perspective\" or \"orthographic\")");
    }
}

void SceneBuilder::Clipping(float hither, float yon) {
    s_->options.hither = hither;
    s_->options.yon = yon;
}

void SceneBuilder::DepthOfField(float fstop, float focalLength, float focalDistance) {
    s_->options.fstop = fstop;
    s_->options.focalLength = focalLength;
    s_->options.focalDistance = focalDistance;
}

void SceneBuilder::Shutter(float open, float close) {
    s_->options.shutterOpen = open;
    s_->options.shutterClose = close;
}

void SceneBuilder::PixelSamples(float xs, float ys) {
    s_->options.pixelSamples[0] = xs;
    s_->options.pixelSamples[1] = ys;
}

void SceneBuilder::PixelFilter(const std::string& filter, float xw, float yw) {
    s_->options.filter = filter;
    s_->options.filterWidth[0] = xw;
    s_->options.filterWidth[1] = yw;
}

void SceneBuilder::Exposure(float gain, float gamma) {
    s_->options.gain = gain;
    s_->options.gamma = gamma;
}

void SceneBuilder::Quantize(const std::string& type, int one, int min, int max, float dither) {
    Quantization q{one, min, max, dither};
    if (type == "rgba")
        s_->options.colorQuantize = q;
    else if (type == "z")
        s_->options.depthQuantize = q;
    else if (!type.empty())
        s_->options.channelQuantize[type] = q;  // Aqsis: an AOV's
    else
        diag_.report(ErrorCode::BadToken, Severity::Error, location(),
                     "Quantize: unknown type \"\" (expected \"rgba\", \"z\" or a channel name)");
}

void SceneBuilder::Display(const std::string& name, const std::string& type,
                           const std::string& mode, ParamList& params) {
    DisplaySpec d;
    bool add = !name.empty() && name[0] == '+';
    d.name = add ? name.substr(1) : name;
    d.type = type;
    d.mode = mode;
    d.params = std::move(params);
    d.loc = location();
    // A Display without '+' replaces the frame's displays; with '+' it adds one.
    if (!add) s_->options.displays.clear();
    s_->options.displays.push_back(std::move(d));
}

void SceneBuilder::DisplayChannel(const std::string& channel, ParamList& params) {
    ChannelSpec c;
    std::string why;
    auto decl = parseTypeDecl(channel, &c.name, &why);
    if (!decl) {
        diag_.report(ErrorCode::BadToken, Severity::Error, location(),
                     "DisplayChannel: bad channel \"" + channel + "\": " + why);
        return;
    }
    c.decl = *decl;
    c.params = std::move(params);
    s_->options.channels.push_back(std::move(c));
}

void SceneBuilder::Hider(const std::string& type, ParamList& params) {
    // "emit" as an integer, or as a float where the file did not declare it (Pixie's scenes).
    if (const Param* emit = params.find("emit"); type == "photon" && emit) {
        if (!emit->ints.empty())
            s_->options.photonEmit = std::max(1, emit->ints[0]);
        else if (!emit->floats.empty())
            s_->options.photonEmit = std::max(1, int(emit->floats[0]));
    }
    if (type != "hidden" && type != "null" && type != "photon") {
        diag_.report(ErrorCode::BadToken, Severity::Warning, location(),
                     "Hider: unknown hider \"" + type + "\"; using \"hidden\"");
    } else {
        s_->options.hider = type;
    }
    std::string filter = params.getString("depthfilter", s_->options.depthFilter);
    if (filter != "min" && filter != "max" && filter != "average" && filter != "midpoint") {
        diag_.report(ErrorCode::BadToken, Severity::Error, location(),
                     "Hider: unknown depthfilter \"" + filter + "\"");
    } else {
        s_->options.depthFilter = filter;
    }
    s_->options.jitter = params.getInt("jitter", s_->options.jitter ? 1 : 0) != 0;
}

void SceneBuilder::Option(const std::string& name, ParamList& params) {
    RenderOptions& o = s_->options;
    static const RenderOptions defaults;
    // A limit that cannot be meant (a zero or negative size) falls back to the default, with a
    // warning: exporters write such values for "unset".
    auto badLimit = [&](const Param& p, const char* want, const std::string& fallback) {
        std::string found;
        for (int v : p.ints) found += (found.empty() ? "" : " ") + std::to_string(v);
        for (float v : p.floats) found += (found.empty() ? "" : " ") + strprintf("%g", v);
        diag_.report(ErrorCode::Range, Severity::Warning, location(),
                     "Option: \"limits\" \"" + p.name + "\" must be " + want + ", not " + found +
                         "; using the default " + fallback);
    };
    for (const Param& p : params) {
        o.values[name + ":" + p.name] = p;
        const bool oneInt = p.ints.size() == 1 && p.floats.empty();
        if (name == "limits" && p.name == "bucketsize") {
            if (p.ints.size() == 2 && p.ints[0] >= 1 && p.ints[1] >= 1) {
                o.bucketSize[0] = std::min(p.ints[0], 1024);
                o.bucketSize[1] = std::min(p.ints[1], 1024);
            } else {
                badLimit(p, "two sizes of at least 1",
                         std::to_string(defaults.bucketSize[0]) + " " +
                             std::to_string(defaults.bucketSize[1]));
                std::copy(defaults.bucketSize, defaults.bucketSize + 2, o.bucketSize);
            }
        } else if (name == "limits" && p.name == "gridsize") {
            if (oneInt && p.ints[0] >= 1) {
                o.gridSize = std::min(p.ints[0], 1 << 16);
            } else {
                badLimit(p, "at least 1", std::to_string(defaults.gridSize));
                o.gridSize = defaults.gridSize;
            }
        } else if (name == "limits" && p.name == "eyesplits") {
            if (oneInt && p.ints[0] >= 0) {
                o.eyeSplits = std::min(p.ints[0], 64);
            } else {
                badLimit(p, "at least 0", std::to_string(defaults.eyeSplits));
                o.eyeSplits = defaults.eyeSplits;
            }
        } else if (name == "searchpath" && p.isString() && !p.strings.empty()) {
            // '&' is the previous value.
            auto expand = [&](std::string& path) { path = expandPrevious(p.strings[0], path); };
            if (p.name == "shader")
                expand(o.shaderPath);
            else if (p.name == "texture")
                expand(o.texturePath);
            else if (p.name == "procedural")
                expand(o.proceduralPath);
        }
        if (!used(kUsedOptions, name, p.name))
            warnOnce("Option: \"" + name + "\" \"" + p.name +
                     "\" is not supported by this renderer; ignored");
    }
}

void SceneBuilder::RelativeDetail(float d) {
    s_->options.relativeDetail = d;
}

void SceneBuilder::Imager(const std::string& name, ParamList& params) {
    s_->options.imager = name == "null" ? std::string() : name;
    s_->options.imagerParams = params;
    s_->options.imagerLoc = location();
}

// Attributes --------------------------------------------------------------------------------

void SceneBuilder::AttributeBegin() {
    s_->attrStack.push_back(attrs_);
    s_->ctmStack.push_back(s_->ctm);
    s_->spaceStack.emplace_back(s_->spaceStack.back());
}

void SceneBuilder::AttributeEnd() {
    popAttributesAndTransform();
    if (s_->spaceStack.size() > 1) s_->spaceStack.pop_back();
}

void SceneBuilder::Attribute(const std::string& name, ParamList& params) {
    Attributes& a = editAttributes();
    for (const Param& p : params) {
        a.values[name + ":" + p.name] = p;
        auto f = [&](float fallback) {
            return p.isFloat() && !p.floats.empty() ? p.floats[0]
                   : p.isInt() && !p.ints.empty()   ? float(p.ints[0])
                                                    : fallback;
        };
        if (name == "identifier" && p.name == "name" && p.isString() && !p.strings.empty()) {
            a.name = p.strings[0];
        } else if (name == "displacementbound" && p.name == "sphere") {
            a.displacementBound = std::max(0.0f, f(0));
        } else if (name == "displacementbound" && p.name == "coordinatesystem" && p.isString()) {
            a.displacementSpace = p.strings.empty() ? "object" : p.strings[0];
        } else if (name == "bound" && p.name == "displacement") {
            // PRMan's older name for "displacementbound" "sphere".
            a.displacementBound = std::max(0.0f, f(0));
        } else if (name == "visibility" && p.name == "camera") {
            a.visibleToCamera = f(1) != 0;
        } else if (name == "visibility" && p.name == "trace") {
            a.visibleToTrace = a.visibleToDiffuse = a.visibleToSpecular = f(1) != 0;
        } else if (name == "visibility" && (p.name == "diffuse" || p.name == "specular")) {
            (p.name == "diffuse" ? a.visibleToDiffuse : a.visibleToSpecular) = f(1) != 0;
            a.visibleToTrace = a.visibleToDiffuse || a.visibleToSpecular;
        } else if (name == "visibility" && p.name == "indirect") {
            a.visibleToIndirect = f(1) != 0;
            a.indirectSet = true;
        } else if (name == "visibility" && p.name == "transmission") {
            // PRMan's older string form: "opaque", "Os" (dimmed by the Opacity), or
            // "transparent" (shadows go through).
            if (p.isString() && !p.strings.empty()) {
                a.visibleToTransmission = p.strings[0] != "transparent";
                a.transmissionOs = p.strings[0] == "Os";
            } else {
                a.visibleToTransmission = f(1) != 0;
                a.transmissionOs = false;
            }
        } else if (name == "trace" && p.name == "tessellation") {
            a.traceTessellation = std::max(0.0f, f(0.05f));
        } else if (name == "trimcurve" && p.name == "sense" && p.isString() && !p.strings.empty()) {
            a.trimSense = p.strings[0];
        }
        if (!used(kUsedAttributes, name, p.name))
            warnOnce("Attribute: \"" + name + "\" \"" + p.name +
                     "\" is not supported by this renderer; ignored");
    }
}

void SceneBuilder::Color(const Floats& c) {
    editAttributes().color = vec3(c);
}
void SceneBuilder::Opacity(const Floats& c) {
    editAttributes().opacity = vec3(c);
}

void SceneBuilder::TextureCoordinates(float s1, float t1, float s2, float t2, float s3, float t3,
                                      float s4, float t4) {
    float c[8] = {s1, t1, s2, t2, s3, t3, s4, t4};
    std::copy(c, c + 8, editAttributes().textureCoords);
}

std::shared_ptr<ShaderBinding> SceneBuilder::bindShader(const std::string& name,
                                                        ParamList& params) {
    auto b = std::make_shared<ShaderBinding>();
    b->name = name;
    b->params = std::move(params);
    b->shaderToCamera = objectToCamera();
    b->loc = location();
    return b;
}

void SceneBuilder::Surface(const std::string& name, ParamList& params) {
    editAttributes().surface = bindShader(name, params);
}
void SceneBuilder::Displacement(const std::string& name, ParamList& params) {
    editAttributes().displacement = bindShader(name, params);
}
void SceneBuilder::Atmosphere(const std::string& name, ParamList& params) {
    editAttributes().atmosphere = bindShader(name, params);
}
void SceneBuilder::Interior(const std::string& name, ParamList& params) {
    editAttributes().interior = bindShader(name, params);
}
void SceneBuilder::Exterior(const std::string& name, ParamList& params) {
    editAttributes().exterior = bindShader(name, params);
}

namespace {
ShaderBindingPtr* shaderSlot(Attributes& a, const std::string& type) {
    if (type == "surface") return &a.surface;
    if (type == "displacement") return &a.displacement;
    if (type == "volume" || type == "atmosphere") return &a.atmosphere;
    if (type == "interior") return &a.interior;
    if (type == "exterior") return &a.exterior;
    return nullptr;
}
}  // namespace

void SceneBuilder::ShaderLayer(const std::string& type, const std::string& name,
                               const std::string& layer, ParamList& params) {
    ShaderBindingPtr* slot = shaderSlot(editAttributes(), type);
    if (!slot) {
        warnOnce("ShaderLayer: layers of \"" + type + "\" shaders are not supported; ignored");
        return;
    }
    // A layer adds to the group the attributes hold; after a plain Surface (or none), it
    // starts a new one.
    auto group = std::make_shared<ShaderBinding>();
    if (*slot && !(*slot)->layers.empty())
        *group = **slot;
    else
        group->loc = location();
    ShaderBinding::Layer l;
    l.handle = layer;
    l.binding = bindShader(name, params);
    group->layers.push_back(l);
    group->name = name;
    group->shaderToCamera = l.binding->shaderToCamera;
    *slot = group;
}

void SceneBuilder::ConnectShaderLayers(const std::string& type, const std::string& layer1,
                                       const std::string& variable1, const std::string& layer2,
                                       const std::string& variable2) {
    ShaderBindingPtr* slot = shaderSlot(editAttributes(), type);
    auto has = [&](const std::string& h) {
        for (const auto& l : (*slot)->layers)
            if (l.handle == h) return true;
        return false;
    };
    if (!slot || !*slot || (*slot)->layers.empty()) {
        diag_.report(ErrorCode::BadHandle, Severity::Error, location(),
                     "ConnectShaderLayers: no \"" + type + "\" shader layers to connect");
        return;
    }
    for (const std::string& h : {layer1, layer2})
        if (!has(h)) {
            diag_.report(ErrorCode::BadHandle, Severity::Error, location(),
                         "ConnectShaderLayers: no \"" + type + "\" layer \"" + h + "\"");
            return;
        }
    auto group = std::make_shared<ShaderBinding>(**slot);
    group->connections.push_back({layer1, variable1, layer2, variable2});
    *slot = group;
}

void SceneBuilder::LightSource(const std::string& name, const Handle& handle, ParamList& params) {
    FrameLight light;
    light.binding = bindShader(name, params);
    light.handle = handle.id;
    int index;
    if (s_->inWorld && s_->scene) {
        index = int(s_->scene->lights.size());
        s_->scene->lights.push_back(light);
    } else {
        index = int(s_->lights.size());
        s_->lights.push_back(light);
    }
    s_->lightHandles[handle.id] = index;
    // A new light is on for the rest of the current attribute block.
    Attributes& a = editAttributes();
    a.lights.insert(std::upper_bound(a.lights.begin(), a.lights.end(), index), index);
}

void SceneBuilder::AreaLightSource(const std::string& name, const Handle& handle,
                                   ParamList& params) {
    // RISpec 3.2 §4.1.2: a light like LightSource, on for the rest of the attribute block,
    // whose shape is the geometry that follows in the block.
    LightSource(name, handle, params);
    const FrameLight& added =
        s_->inWorld && s_->scene ? s_->scene->lights.back() : s_->lights.back();
    if (s_->inWorld && s_->scene)
        s_->scene->lights.back().area = true;
    else
        s_->lights.back().area = true;
    editAttributes().areaLight = added.binding;
}

void SceneBuilder::Illuminate(const Handle& light, int on) {
    auto it = s_->lightHandles.find(light.id);
    if (it == s_->lightHandles.end()) {
        diag_.report(ErrorCode::BadHandle, Severity::Error, location(),
                     "Illuminate: no light source has the handle \"" + light.id + "\"");
        return;
    }
    Attributes& a = editAttributes();
    auto pos = std::lower_bound(a.lights.begin(), a.lights.end(), it->second);
    bool present = pos != a.lights.end() && *pos == it->second;
    if (on && !present) a.lights.insert(pos, it->second);
    if (!on && present) a.lights.erase(pos);
}

void SceneBuilder::ShadingRate(float size) {
    editAttributes().shadingRate = size;
}
void SceneBuilder::ShadingInterpolation(const std::string& type) {
    editAttributes().smoothShading = type == "smooth";
}
void SceneBuilder::Matte(int onoff) {
    editAttributes().matte = onoff != 0;
}
void SceneBuilder::Sides(int sides) {
    editAttributes().sides = sides;
}

void SceneBuilder::Detail(const BoundBox& b) {
    // The box's corners in world space (current space in an object definition), at shutter
    // open: the renderer measures the box's raster area against the DetailRanges.
    const Mat4 m = s_->ctm.at(0.0f);
    std::vector<Vec3>& corners = editAttributes().detailCorners;
    corners.clear();
    for (int c = 0; c < 8; ++c)
        corners.push_back(
            transformPoint(m, Vec3(b[c & 1], b[2 + ((c >> 1) & 1)], b[4 + (c >> 2)])));
}

void SceneBuilder::DetailRange(float offLow, float onLow, float onHigh, float offHigh) {
    Attributes& a = editAttributes();
    a.hasDetailRange = true;
    a.detailRange[0] = offLow;
    a.detailRange[1] = onLow;
    a.detailRange[2] = onHigh;
    a.detailRange[3] = offHigh;
}

void SceneBuilder::Orientation(const std::string& o) {
    // "outside"/"inside": relative to the handedness of the current transformation now.
    bool currentLeft = glm::determinant(glm::mat3(objectToCamera().sample(0))) > 0;
    Attributes& a = editAttributes();
    if (o == "lh")
        a.orientationLeftHanded = true;
    else if (o == "rh")
        a.orientationLeftHanded = false;
    else if (o == "inside")
        a.orientationLeftHanded = !currentLeft;
    else
        a.orientationLeftHanded = currentLeft;
}

void SceneBuilder::ReverseOrientation() {
    Attributes& a = editAttributes();
    a.orientationLeftHanded = !a.orientationLeftHanded;
}

void SceneBuilder::Basis(const BasisArg& ub, int ustep, const BasisArg& vb, int vstep) {
    Attributes& a = editAttributes();
    auto set = [&](const BasisArg& b, std::array<float, 16>& m) {
        int step;
        if (b.name.empty())
            m = b.matrix;
        else
            standardBasis(b.name, m, step);
    };
    set(ub, a.ubasis);
    set(vb, a.vbasis);
    a.ustep = ustep;
    a.vstep = vstep;
}

void SceneBuilder::TrimCurve(const Ints& ncurves, const Ints& order, const Floats& knot,
                             const Floats& min, const Floats& max, const Ints& n, const Floats& u,
                             const Floats& v, const Floats& w) {
    auto t = std::make_shared<TrimLoops>();
    t->ncurves = ncurves;
    t->order = order;
    t->knot = knot;
    t->min = min;
    t->max = max;
    t->n = n;
    t->u = u;
    t->v = v;
    t->w = w;
    editAttributes().trims = std::move(t);
}

}  // namespace reyes
