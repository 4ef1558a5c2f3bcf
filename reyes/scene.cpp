#include "reyes/scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "reyes/scene_state.h"

#define GLM_ENABLE_EXPERIMENTAL
#include <glm/gtc/matrix_transform.hpp>

#include "reyes/geometry/geometry.h"
#include "reyes/geometry/nurbs.h"
#include "reyes/geometry/teapot.h"
#include "reyes/procedural.h"
#include "reyes/search_path.h"
#include "shading/texture.h"
#include "util/hash.h"

namespace reyes {

SceneBuilder::SceneBuilder(Diagnostics& diag, FrameCallback onFrame)
    : diag_(diag), onFrame_(std::move(onFrame)), s_(std::make_unique<State>()),
      attrs_(std::make_shared<Attributes>()) {
    // As RMAN_SHADERPATH and RMAN_TEXTUREPATH do for PRMan.
    s_->options.shaderPath = initialSearchPath("REYES_SHADER_PATH", s_->options.shaderPath);
    s_->options.texturePath = initialSearchPath("REYES_TEXTURE_PATH", s_->options.texturePath);
}

SceneBuilder::~SceneBuilder() = default;

void SceneBuilder::setParser(RibParser* parser) {
    parser_ = parser;
    if (procedurals_) procedurals_->setParser(parser);
}

const RenderOptions& SceneBuilder::options() const {
    return s_->scene ? s_->scene->options : s_->options;
}

void SceneBuilder::beginProcedural(const SceneBuilder& world, const PrimitiveContext& parent,
                                   std::shared_ptr<ProceduralHost> host) {
    const State& w = *world.s_;
    s_->options = world.options();
    s_->inFrame = s_->inWorld = true;
    s_->worldToCamera = w.worldToCamera;
    s_->frame = w.frame;
    s_->scene = std::make_unique<FrameScene>();
    s_->scene->options = s_->options;
    s_->scene->worldToCamera = w.worldToCamera;
    s_->scene->frameNumber = w.frame;
    if (w.scene) s_->scene->lights = w.scene->lights;
    s_->lightHandles = w.lightHandles;
    s_->spaceStack = {w.spaceStack.back()};
    s_->outer = &w;
    s_->proceduralDepth = parent.proceduralDepth + 1;
    attrs_ = parent.attrs;
    s_->ctm = parent.objectToWorld;
    procedurals_ = std::move(host);
}

std::vector<FramePrimitive> SceneBuilder::takePrimitives() {
    if (!s_->scene) return {};
    return std::move(s_->scene->primitives);
}

void SceneBuilder::warnOnce(const std::string& what) {
    if (std::find(warned_.begin(), warned_.end(), what) != warned_.end()) return;
    warned_.push_back(what);
    diag_.report(ErrorCode::Unimplement, Severity::Warning, location(), what);
}

void SceneBuilder::unhandled(Request& r) {
    // Typed geometric calls (Ri's default methods pack them): through the geometry table.
    if (const GeometryType* g = findGeometry(r.name)) {
        buildGeometry(*g, {r}, {0.0f});
        return;
    }
    warnOnce(r.name + ": not supported by this renderer yet; ignored");
}

namespace {

// FNV-1a, 64 bits, over the bytes of a world-block request.
struct WorldHash {
    uint64_t h = kKeyBasis;
    void bytes(const void* p, size_t n) {
        h = fnv1a(std::string_view(static_cast<const char*>(p), n), h);
    }
    void text(const std::string& s) {
        const uint64_t n = s.size();
        bytes(&n, sizeof n);
        bytes(s.data(), s.size());
    }
    template <class T>
    void values(const std::vector<T>& v) {
        const uint64_t n = v.size();
        bytes(&n, sizeof n);
        if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
    }
    void texts(const std::vector<std::string>& v) {
        const uint64_t n = v.size();
        bytes(&n, sizeof n);
        for (const auto& s : v) text(s);
    }
    void request(const Request& r) {
        text(r.name);
        for (const Arg& a : r.args) {
            bytes(&a.kind, sizeof a.kind);
            bytes(&a.f, sizeof a.f);
            bytes(&a.i, sizeof a.i);
            text(a.s);
            values(a.floats);
            values(a.ints);
            texts(a.strings);
        }
        for (const Param& p : r.params) {
            text(p.name);
            values(p.floats);
            values(p.ints);
            texts(p.strings);
        }
    }
};

// Where things are placed, not what they are: left out of the shape key.
bool placesOnly(const std::string& name) {
    static const std::set<std::string> transforms = {"Identity", "Transform", "ConcatTransform", "Translate",
                                                     "Rotate", "Scale", "Skew", "Perspective",
                                                     "TransformBegin", "TransformEnd"};
    return transforms.count(name) > 0;
}

}  // namespace

bool SceneBuilder::dispatch(Request& r) {
    if (s_->inWorld && s_->scene && !s_->outer) {
        // The request's bytes are hashed once, then folded into each key.
        WorldHash request;
        request.request(r);
        auto fold = [&](uint64_t& key) {
            WorldHash k{key};
            k.bytes(&request.h, sizeof request.h);
            key = k.h;
        };
        fold(s_->scene->worldKey);
        if (!placesOnly(r.name)) fold(s_->scene->shapeKey);
    }
    if (s_->inMotion) {
        if (r.name == "MotionEnd") {
            setLocation(r.loc);
            endMotion();
        } else {
            s_->motionRequests.push_back(r);
        }
        return true;
    }
    if (r.name == "MotionBegin") {
        s_->inMotion = true;
        s_->motionTimes = r.args[0].floats;
        s_->motionRequests.clear();
        return true;
    }
    // A primitive outside a motion block: a motion block of one sample at time 0.
    if (const GeometryType* g = findGeometry(r.name)) {
        buildGeometry(*g, {r}, {0.0f});
        return true;
    }
    return Ri::dispatch(r);
}

Attributes& SceneBuilder::editAttributes() {
    // Copy on write: grids and primitives keep the attribute state they were made with.
    if (attrs_.use_count() > 1) attrs_ = std::make_shared<Attributes>(*attrs_);
    return const_cast<Attributes&>(*attrs_);
}

MotionTransform SceneBuilder::objectToCamera() const {
    return s_->inWorld ? s_->ctm.then(s_->worldToCamera) : s_->ctm;
}

// Structure ---------------------------------------------------------------------------------

void SceneBuilder::FrameBegin(int frame) {
    s_->optionStack.push_back(s_->options);
    s_->objectStack.push_back(s_->objects);
    s_->attrStack.push_back(attrs_);
    s_->ctmStack.push_back(s_->ctm);
    s_->frame = frame;
    s_->inFrame = true;
}

// The attributes and transformation saved at the matching begin (the validator reports
// unbalanced blocks; an extra end leaves the state as it is).
void SceneBuilder::popAttributesAndTransform() {
    if (!s_->attrStack.empty()) {
        attrs_ = s_->attrStack.back();
        s_->attrStack.pop_back();
    }
    if (!s_->ctmStack.empty()) {
        s_->ctm = s_->ctmStack.back();
        s_->ctmStack.pop_back();
    }
}

void SceneBuilder::FrameEnd() {
    if (!s_->optionStack.empty()) {
        s_->options = std::move(s_->optionStack.back());
        s_->optionStack.pop_back();
    }
    popAttributesAndTransform();
    if (!s_->objectStack.empty()) {
        s_->objects = std::move(s_->objectStack.back());
        s_->objectStack.pop_back();
    }
    s_->inFrame = false;
}

void SceneBuilder::WorldBegin() {
    s_->objectStack.push_back(s_->objects);
    s_->attrStack.push_back(attrs_);
    s_->ctmStack.push_back(s_->ctm);
    s_->worldToCamera = s_->ctm;
    s_->ctm = MotionTransform();
    s_->inWorld = true;
    // Primitives are numbered per world: the numbers order their pieces where depths tie (and
    // so which records the irradiance cache makes first), and a frame must not depend on the
    // frames before it.
    s_->nextId = 0;
    s_->scene = std::make_unique<FrameScene>();
    s_->scene->options = s_->options;
    // Relative folders are resolved here too, from the folder of the file with WorldBegin
    // (the shot's, usually): a shader named in a part in another folder is still found beside
    // the shot, and textures are looked up by shaders, far from any RIB file.
    auto resolve = [&](const std::string& path) {
        std::string out;
        for (const std::string& d : searchFolders(path, location(), "@"))
            out += (out.empty() ? "" : ":") + d;
        return out.empty() ? std::string(".") : out;
    };
    s_->scene->options.shaderPath = resolve(s_->options.shaderPath);
    s_->scene->options.texturePath = resolve(s_->options.texturePath);
    s_->scene->worldToCamera = s_->worldToCamera;
    s_->scene->frameNumber = s_->frame;
    s_->scene->lights = s_->lights;
    s_->scene->worldKey = s_->scene->shapeKey = kKeyBasis;
    s_->spaceStack.emplace_back(s_->spaceStack.back());
    s_->spaceStack.back()["world"] = s_->worldToCamera;
}

void SceneBuilder::WorldEnd() {
    if (s_->outer) return;  // a procedural's RIB cannot end the world (the validator says so)
    s_->inWorld = false;
    if (s_->scene) {
        ++framesRendered_;
        if (onFrame_) onFrame_(*s_->scene);
        s_->scene.reset();
    }
    if (s_->spaceStack.size() > 1) s_->spaceStack.pop_back();
    popAttributesAndTransform();
    // Lights and objects of the world end with it; those from before it stay.
    s_->lightHandles.clear();
    if (!s_->objectStack.empty()) {
        s_->objects = std::move(s_->objectStack.back());
        s_->objectStack.pop_back();
    }
}

// Transformations ---------------------------------------------------------------------------

void SceneBuilder::concat(const Mat4& m) { s_->ctm.concatenate(m); }

void SceneBuilder::Identity() { s_->ctm = MotionTransform(); }
void SceneBuilder::Transform(const Matrix& m) { s_->ctm = MotionTransform(fromRib(m)); }
void SceneBuilder::ConcatTransform(const Matrix& m) { concat(fromRib(m)); }
void SceneBuilder::Translate(float dx, float dy, float dz) {
    concat(glm::translate(Mat4(1.0f), Vec3(dx, dy, dz)));
}
void SceneBuilder::Rotate(float angle, float dx, float dy, float dz) {
    Vec3 axis(dx, dy, dz);
    if (glm::dot(axis, axis) == 0.0f) {
        diag_.report(ErrorCode::Math, Severity::Error, location(), "Rotate: the axis is zero");
        return;
    }
    concat(glm::rotate(Mat4(1.0f), radians(angle), axis));
}
void SceneBuilder::Scale(float sx, float sy, float sz) {
    concat(glm::scale(Mat4(1.0f), Vec3(sx, sy, sz)));
}

void SceneBuilder::Skew(float angle, float dx1, float dy1, float dz1, float dx2, float dy2,
                        float dz2) {
    // Shear along a2 in proportion to the a1 component, so that vector1 turns by `angle`
    // towards vector2 in their plane.
    Vec3 d1(dx1, dy1, dz1), d2(dx2, dy2, dz2);
    if (glm::dot(d2, d2) == 0.0f) return;
    Vec3 a2 = glm::normalize(d2);
    Vec3 o = d1 - a2 * glm::dot(d1, a2);
    if (glm::dot(o, o) == 0.0f) return;
    Vec3 a1 = glm::normalize(o);
    float an1 = glm::dot(d1, a1), an2 = glm::dot(d1, a2);
    float alpha = std::atan2(an2, an1);
    float target = alpha + radians(angle);
    if (target >= 0.5f * kPi || target <= -0.5f * kPi) {
        diag_.report(ErrorCode::Range, Severity::Error, location(),
                     "Skew: the angle turns vector1 past vector2");
        return;
    }
    float k = std::tan(target) - std::tan(alpha);
    Mat4 m(1.0f);
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) m[c][r] += k * a2[r] * a1[c];
    concat(m);
}

void SceneBuilder::Perspective(float) {
    warnOnce("Perspective: a perspective transformation is not supported; use Projection");
}

void SceneBuilder::CoordinateSystem(const std::string& space) {
    s_->spaceStack.front()[space] = objectToCamera();
    for (auto& level : s_->spaceStack) level[space] = objectToCamera();
    if (s_->scene) s_->scene->spaces[space] = objectToCamera();
}

void SceneBuilder::ScopedCoordinateSystem(const std::string& space) {
    s_->spaceStack.back()[space] = objectToCamera();
    if (s_->scene) s_->scene->spaces[space] = objectToCamera();
}

void SceneBuilder::CoordSysTransform(const std::string& space) {
    MotionTransform toCamera;
    if (space == "camera") {
        toCamera = MotionTransform();
    } else if (space == "world") {
        toCamera = s_->worldToCamera;
    } else {
        auto it = s_->spaceStack.back().find(space);
        if (it == s_->spaceStack.back().end()) {
            diag_.report(ErrorCode::BadToken, Severity::Error, location(),
                         "CoordSysTransform: unknown coordinate system \"" + space + "\"");
            return;
        }
        toCamera = it->second;
    }
    // The current coordinate system becomes `space`: object->camera = toCamera.
    s_->ctm = s_->inWorld ? toCamera.then(s_->worldToCamera.inverse()) : toCamera;
}

void SceneBuilder::TransformBegin() { s_->ctmStack.push_back(s_->ctm); }
void SceneBuilder::TransformEnd() {
    if (s_->ctmStack.empty()) return;
    s_->ctm = s_->ctmStack.back();
    s_->ctmStack.pop_back();
}

// Motion blocks -----------------------------------------------------------------------------

namespace {

bool transformMatrix(const Request& r, Mat4& m) {
    const auto& a = r.args;
    if (r.name == "Translate") m = glm::translate(Mat4(1.0f), Vec3(a[0].f, a[1].f, a[2].f));
    else if (r.name == "Rotate") {
        Vec3 axis(a[1].f, a[2].f, a[3].f);
        if (glm::dot(axis, axis) == 0.0f) return false;
        m = glm::rotate(Mat4(1.0f), radians(a[0].f), axis);
    } else if (r.name == "Scale") m = glm::scale(Mat4(1.0f), Vec3(a[0].f, a[1].f, a[2].f));
    else if (r.name == "ConcatTransform" || r.name == "Transform") {
        std::array<float, 16> v{};
        std::copy_n(a[0].floats.begin(), 16, v.begin());
        m = fromRib(v);
    } else return false;
    return true;
}

}  // namespace

void SceneBuilder::endMotion() {
    s_->inMotion = false;
    std::vector<Request> samples = std::move(s_->motionRequests);
    std::vector<float> times = s_->motionTimes;
    if (samples.empty()) return;
    const std::string name = samples[0].name;
    if (name == "Translate" || name == "Rotate" || name == "Scale" || name == "ConcatTransform" ||
        name == "Transform") {
        std::vector<Mat4> mats;
        for (const Request& r : samples) {
            Mat4 m;
            if (!transformMatrix(r, m)) m = Mat4(1.0f);
            mats.push_back(m);
        }
        MotionTransform motion(times, mats);
        if (name == "Transform") s_->ctm = motion;
        else s_->ctm.concatenate(motion);
        return;
    }
    if (const GeometryType* g = findGeometry(name)) {
        buildGeometry(*g, samples, times);
        return;
    }
    // Anything else that may appear in a motion block (Color, shaders, Skew...): the first
    // sample, without motion.
    if (name != "Skew") warnOnce(name + ": motion blur of this request is not supported; using the first sample");
    Ri::dispatch(samples[0]);
}

// A geometric request (every sample of its motion block) through the geometry table.
class SceneBuilder::GeometryDoor final : public GeometrySink {
  public:
    explicit GeometryDoor(SceneBuilder& b) : b_(b) {}
    const Attributes& attributes() const override { return *b_.attrs_; }
    void add(std::shared_ptr<const PrimitiveFactory> factory,
             std::shared_ptr<const Attributes> own) override {
        if (!own) {
            b_.addPrimitive(std::move(factory));
            return;
        }
        const AttributesPtr saved = b_.attrs_;
        b_.attrs_ = std::move(own);
        b_.addPrimitive(std::move(factory));
        b_.attrs_ = saved;
    }
    void warnOnce(const std::string& what) override { b_.warnOnce(what); }
    Diagnostics& diagnostics() override { return b_.diag_; }
    void setLocation(const SourceLoc& loc) override { b_.setLocation(loc); }
    const SourceLoc& location() const override { return b_.location(); }
    int colorSamples() const override { return b_.colorSamples(); }

  private:
    SceneBuilder& b_;
};

void SceneBuilder::buildGeometry(const GeometryType& type, const std::vector<Request>& samples,
                                 const std::vector<float>& times) {
    GeometryDoor door(*this);
    type.build(door, GeometrySamples(samples, times));
}

// Objects and solids ------------------------------------------------------------------------

void SceneBuilder::SolidBegin(const std::string& op) {
    CsgNode node;
    if (op == "primitive") node.op = CsgNode::Op::Primitive;
    else if (op == "union") node.op = CsgNode::Op::Union;
    else if (op == "intersection") node.op = CsgNode::Op::Intersection;
    else if (op == "difference") node.op = CsgNode::Op::Difference;
    else {
        warnOnce("SolidBegin: unknown operation \"" + op + "\"; taken as \"union\"");
        node.op = CsgNode::Op::Union;
    }
    const int previous = attrs_->csgSolid;
    if (!s_->scene || s_->defining) {
        // Outside a world, or in an object definition: the surfaces render as they are.
        if (s_->defining) warnOnce("SolidBegin in an object definition: CSG is not applied to instances");
        s_->solids.push_back({-1, previous});
        return;
    }
    std::vector<CsgNode>& tree = s_->scene->csg;
    node.parent = s_->solids.empty() ? -1 : s_->solids.back().node;
    const int id = int(tree.size());
    tree.push_back(node);
    if (node.parent >= 0) tree[size_t(node.parent)].children.push_back(id);
    s_->solids.push_back({id, previous});
    if (node.op == CsgNode::Op::Primitive) editAttributes().csgSolid = id;
}

void SceneBuilder::SolidEnd() {
    if (s_->solids.empty()) return;  // the validator reports unbalanced blocks
    const State::OpenSolid open = s_->solids.back();
    s_->solids.pop_back();
    if (attrs_->csgSolid != open.previousSolid) editAttributes().csgSolid = open.previousSolid;
}

void SceneBuilder::ObjectBegin(const Handle& handle) {
    s_->definingName = handle.id;
    s_->objects[handle.id].clear();
    s_->defining = &s_->objects[handle.id];
    s_->attrsAtObjectBegin = attrs_;
    s_->ctmAtObjectBegin = s_->ctm;
    AttributeBegin();
}

void SceneBuilder::ObjectEnd() {
    AttributeEnd();
    s_->defining = nullptr;
}

void SceneBuilder::ObjectInstance(const Handle& handle) {
    // A procedural sees its own objects, then those of the world it expands in.
    const std::vector<State::ObjectPrim>* object = nullptr;
    for (const State* st = s_.get(); st && !object; st = st->outer) {
        auto found = st->objects.find(handle.id);
        if (found != st->objects.end()) object = &found->second;
    }
    if (!object || !s_->scene) {
        diag_.report(ErrorCode::BadHandle, Severity::Error, location(),
                     "ObjectInstance: no object has the handle \"" + handle.id + "\"");
        return;
    }
    for (const State::ObjectPrim& p : *object) {
        auto ctx = std::make_shared<PrimitiveContext>();
        // Attributes set inside the definition stay; otherwise the instance's apply.
        ctx->attrs = p.ownAttributes ? p.attrs : attrs_;
        ctx->objectToWorld = p.localToObject.then(s_->ctm);
        ctx->loc = p.loc;
        ctx->id = s_->nextId++;
        ctx->proceduralDepth = s_->proceduralDepth;
        s_->scene->primitives.push_back({ctx, p.factory});
    }
}

void SceneBuilder::addPrimitive(std::shared_ptr<const PrimitiveFactory> factory) {
    if (s_->defining) {
        State::ObjectPrim p;
        p.factory = std::move(factory);
        p.attrs = attrs_;
        p.ownAttributes = attrs_ != s_->attrsAtObjectBegin;
        p.localToObject = s_->ctm.then(s_->ctmAtObjectBegin.inverse());
        p.loc = location();
        s_->defining->push_back(std::move(p));
        return;
    }
    if (!s_->scene) return;
    auto ctx = std::make_shared<PrimitiveContext>();
    ctx->attrs = attrs_;
    ctx->objectToWorld = s_->ctm;
    ctx->loc = location();
    ctx->id = s_->nextId++;
    ctx->proceduralDepth = s_->proceduralDepth;
    s_->scene->primitives.push_back({ctx, std::move(factory)});
}

// Textures (RISpec 3.2 §8): tiled, mip-mapped OpenEXR files. The picture is found from the
// working directory, then beside the RIB file; the texture is written where it is named.
namespace {
std::string besideRib(const std::string& name, const SourceLoc& loc) {
    std::error_code ec;
    if (std::filesystem::exists(name, ec) || !loc.file) return name;
    std::filesystem::path p = std::filesystem::path(*loc.file).parent_path() / name;
    return std::filesystem::exists(p, ec) ? p.string() : name;
}
}  // namespace

void SceneBuilder::MakeTexture(const std::string& picture, const std::string& texture,
                               const std::string& swrap, const std::string& twrap,
                               const std::string&, float, float, ParamList& params) {
    std::string why;
    if (!makeTexture(besideRib(picture, location()), texture, wrapNamed(swrap), wrapNamed(twrap),
                     why, params.getString("colorspace", "")))
        diag_.report(ErrorCode::BadFile, Severity::Error, location(),
                     "MakeTexture: cannot make \"" + texture + "\" from \"" + picture + "\": " + why);
}

void SceneBuilder::MakeShadow(const std::string& picture, const std::string& texture,
                              ParamList&) {
    std::string why;
    if (!makeShadow(besideRib(picture, location()), texture, why))
        diag_.report(ErrorCode::BadFile, Severity::Error, location(),
                     "MakeShadow: cannot make \"" + texture + "\" from \"" + picture + "\": " + why);
}

void SceneBuilder::MakeCubeFaceEnvironment(const std::string& px, const std::string& nx,
                                           const std::string& py, const std::string& ny,
                                           const std::string& pz, const std::string& nz,
                                           const std::string& texture, float, const std::string&,
                                           float, float, ParamList&) {
    const std::string faces[6] = {besideRib(px, location()), besideRib(nx, location()),
                                  besideRib(py, location()), besideRib(ny, location()),
                                  besideRib(pz, location()), besideRib(nz, location())};
    std::string why;
    if (!makeCubeEnvironment(faces, texture, why))
        diag_.report(ErrorCode::BadFile, Severity::Error, location(),
                     "MakeCubeFaceEnvironment: cannot make \"" + texture + "\": " + why);
}

void SceneBuilder::MakeLatLongEnvironment(const std::string& picture, const std::string& texture,
                                          const std::string&, float, float, ParamList&) {
    std::string why;
    // Around the horizon it repeats; at the poles it stops.
    if (!makeTexture(besideRib(picture, location()), texture, TextureWrap::Periodic,
                     TextureWrap::Clamp, why))
        diag_.report(ErrorCode::BadFile, Severity::Error, location(),
                     "MakeLatLongEnvironment: cannot make \"" + texture + "\" from \"" + picture +
                         "\": " + why);
}

void SceneBuilder::Procedural(const std::string& name, const Strings& args, const BoundBox& b) {
    size_t wanted = name == "DelayedReadArchive" ? 1
                    : name == "RunProgram" || name == "DynamicLoad" ? 2
                                                                     : 0;
    if (wanted == 0) {
        diag_.report(ErrorCode::BadToken, Severity::Error, location(),
                     "Procedural: unknown procedural \"" + name +
                         "\" (expected DelayedReadArchive, RunProgram or DynamicLoad)");
        return;
    }
    if (args.size() < wanted) {
        diag_.report(ErrorCode::MissingData, Severity::Error, location(),
                     "Procedural \"" + name + "\": expected " + std::to_string(wanted) +
                         " strings, got " + std::to_string(args.size()));
        return;
    }
    ProceduralCall call;
    call.kind = name;
    call.args = args;
    call.bound = Bound3(Vec3(b[0], b[2], b[4]), Vec3(b[1], b[3], b[5]));
    call.loc = location();
    addProcedural(std::move(call));
}

void SceneBuilder::ProceduralCallback(std::shared_ptr<ProceduralFunction> procedural,
                                      const BoundBox& b) {
    ProceduralCall call;
    call.kind = "plug-in procedural";
    call.function = std::move(procedural);
    call.bound = Bound3(Vec3(b[0], b[2], b[4]), Vec3(b[1], b[3], b[5]));
    call.loc = location();
    addProcedural(std::move(call));
}

void SceneBuilder::addProcedural(ProceduralCall call) {
    if (!procedurals_) {
        procedurals_ = std::make_shared<ProceduralHost>(*this, diag_);
        procedurals_->setParser(parser_);
    }
    addPrimitive(makeProcedural(procedurals_, std::move(call)));
}

// Geometry ----------------------------------------------------------------------------------

void SceneBuilder::Geometry(const std::string& type, ParamList& params) {
    // RISpec 3.2 Geometry: primitives an implementation knows by name. PRMan's one is
    // "teapot", Newell's teapot as the bicubic Bezier patches it is (z up, the spout towards
    // +x, its bottom at z = 0); other names are another renderer's.
    if (type != "teapot") {
        warnOnce("Geometry \"" + type + "\": not known to this renderer; ignored");
        return;
    }
    // Bezier patches whatever the current Basis; the attributes otherwise stay.
    const AttributesPtr saved = attrs_;
    if (attrs_->ubasis != bezierBasis() || attrs_->vbasis != bezierBasis()) {
        auto bezier = std::make_shared<Attributes>(*attrs_);
        bezier->ubasis = bezier->vbasis = bezierBasis();
        bezier->ustep = bezier->vstep = 3;
        attrs_ = bezier;
    }
    for (const auto& patch : kTeapotPatches) {
        ParamList list;
        Param P;
        P.name = "P";
        P.decl.storage = StorageClass::Vertex;
        P.decl.type = ParamType::Point;
        for (int i : patch) P.floats.insert(P.floats.end(), kTeapotPoints[i], kTeapotPoints[i] + 3);
        list.items.push_back(std::move(P));
        // Constant and uniform values (one for the whole teapot) go with every patch.
        for (const Param& p : params)
            if (p.decl.storage == StorageClass::Constant || p.decl.storage == StorageClass::Uniform)
                list.items.push_back(p);
        Patch("bicubic", list);
    }
    attrs_ = saved;
}

}  // namespace reyes
