// SceneBuilder: the renderer's Ri target. Keeps RISpec's option, attribute and transformation
// state, turns geometric requests into primitives, and hands each finished frame (at WorldEnd)
// to a callback that renders it.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "reyes/frame.h"
#include "ribparse/ri.h"

namespace reyes {

class RibParser;
class ProceduralHost;
struct ProceduralCall;

class SceneBuilder : public Ri {
public:
    using FrameCallback = std::function<void(FrameScene& frame)>;
    SceneBuilder(Diagnostics& diag, FrameCallback onFrame);
    ~SceneBuilder() override;

    /// The parser, for DelayedReadArchive (procedurals read their archives through it).
    void setParser(RibParser* parser);

    /// Procedural expansion: requests continue `world`'s current frame inside its world block,
    /// with the attributes and transformation of `parent`; the primitives they make are
    /// collected by takePrimitives().
    void beginProcedural(const SceneBuilder& world, const PrimitiveContext& parent,
                         std::shared_ptr<ProceduralHost> host);
    std::vector<FramePrimitive> takePrimitives();
    /// The current options (those of the frame, inside a world block).
    const RenderOptions& options() const;

    bool dispatch(Request& r) override;
    void unhandled(Request& r) override;

    void Declare(const std::string&, const std::string&) override {}
    void Version(float) override {}
    void ArchiveRecord(const std::string&, const std::string&) override {}
    void ErrorHandler(const std::string&) override {}
    void FrameBegin(int frame) override;
    void FrameEnd() override;
    void WorldBegin() override;
    void WorldEnd() override;
    void Format(int xres, int yres, float pixelAspect) override;
    void FrameAspectRatio(float aspect) override;
    void ScreenWindow(float left, float right, float bottom, float top) override;
    void CropWindow(float xmin, float xmax, float ymin, float ymax) override;
    void Projection(const std::string& name, ParamList& params) override;
    void Clipping(float hither, float yon) override;
    void DepthOfField(float fstop, float focalLength, float focalDistance) override;
    void Shutter(float open, float close) override;
    void PixelSamples(float xs, float ys) override;
    void PixelFilter(const std::string& filter, float xw, float yw) override;
    void Exposure(float gain, float gamma) override;
    void Quantize(const std::string& type, int one, int min, int max, float dither) override;
    void Display(const std::string& name, const std::string& type, const std::string& mode,
                 ParamList& params) override;
    void DisplayChannel(const std::string& channel, ParamList& params) override;
    void Hider(const std::string& type, ParamList& params) override;
    void Option(const std::string& name, ParamList& params) override;
    void PixelVariance(float) override {}
    void RelativeDetail(float d) override;
    void ColorSamples(const Floats&, const Floats&) override {}
    void Imager(const std::string& name, ParamList& params) override;

    void AttributeBegin() override;
    void AttributeEnd() override;
    void Attribute(const std::string& name, ParamList& params) override;
    void Color(const Floats& c) override;
    void Opacity(const Floats& c) override;
    void TextureCoordinates(float s1, float t1, float s2, float t2, float s3, float t3, float s4,
                            float t4) override;
    void Surface(const std::string& name, ParamList& params) override;
    void Displacement(const std::string& name, ParamList& params) override;
    void Atmosphere(const std::string& name, ParamList& params) override;
    void Interior(const std::string& name, ParamList& params) override;
    void Exterior(const std::string& name, ParamList& params) override;
    void ShaderLayer(const std::string& type, const std::string& name, const std::string& layer,
                     ParamList& params) override;
    void ConnectShaderLayers(const std::string& type, const std::string& layer1,
                             const std::string& variable1, const std::string& layer2,
                             const std::string& variable2) override;
    void LightSource(const std::string& name, const Handle& handle, ParamList& params) override;
    void AreaLightSource(const std::string& name, const Handle& handle, ParamList& params) override;
    void Illuminate(const Handle& light, int on) override;
    void ShadingRate(float size) override;
    void ShadingInterpolation(const std::string& type) override;
    void Matte(int onoff) override;
    void Sides(int sides) override;
    void Detail(const BoundBox& bound) override;
    void DetailRange(float offLow, float onLow, float onHigh, float offHigh) override;
    void Orientation(const std::string& orientation) override;
    void ReverseOrientation() override;
    void Basis(const BasisArg& ubasis, int ustep, const BasisArg& vbasis, int vstep) override;
    void TrimCurve(const Ints& ncurves, const Ints& order, const Floats& knot, const Floats& min,
                   const Floats& max, const Ints& n, const Floats& u, const Floats& v,
                   const Floats& w) override;

    void Identity() override;
    void Transform(const Matrix& m) override;
    void ConcatTransform(const Matrix& m) override;
    void Perspective(float fov) override;
    void Translate(float dx, float dy, float dz) override;
    void Rotate(float angle, float dx, float dy, float dz) override;
    void Scale(float sx, float sy, float sz) override;
    void Skew(float angle, float dx1, float dy1, float dz1, float dx2, float dy2,
              float dz2) override;
    void CoordinateSystem(const std::string& space) override;
    void ScopedCoordinateSystem(const std::string& space) override;
    void CoordSysTransform(const std::string& space) override;
    void TransformBegin() override;
    void TransformEnd() override;

    void SolidBegin(const std::string& op) override;
    void SolidEnd() override;
    void ObjectBegin(const Handle& handle) override;
    void ObjectEnd() override;
    void ObjectInstance(const Handle& handle) override;

    void MakeTexture(const std::string& picture, const std::string& texture,
                     const std::string& swrap, const std::string& twrap, const std::string& filter,
                     float swidth, float twidth, ParamList& params) override;
    void MakeShadow(const std::string& picture, const std::string& texture,
                    ParamList& params) override;
    void MakeCubeFaceEnvironment(const std::string& px, const std::string& nx,
                                 const std::string& py, const std::string& ny,
                                 const std::string& pz, const std::string& nz,
                                 const std::string& texture, float fov, const std::string& filter,
                                 float swidth, float twidth, ParamList& params) override;
    void MakeLatLongEnvironment(const std::string& picture, const std::string& texture,
                                const std::string& filter, float swidth, float twidth,
                                ParamList& params) override;
    void Procedural(const std::string& name, const Strings& args, const BoundBox& bound) override;
    void ProceduralCallback(std::shared_ptr<ProceduralFunction> procedural,
                            const BoundBox& bound) override;
    void Geometry(const std::string& type, ParamList& params) override;

    int framesRendered() const { return framesRendered_; }

    /// Geometry for the primitive being created (inside or outside object definitions).
    void addPrimitive(std::shared_ptr<const PrimitiveFactory> factory);
    void addProcedural(ProceduralCall call);
    const Attributes& attributes() const { return *attrs_; }
    int colorSamples() const { return 3; }
    Diagnostics& diagnostics() { return diag_; }

private:
    struct State;
    struct MotionBlock;
    /// Geometric requests go through the geometry table (reyes/geometry/): every motion sample.
    class GeometryDoor;
    void buildGeometry(const struct GeometryType& type, const std::vector<Request>& samples,
                       const std::vector<float>& times);

    Attributes& editAttributes();
    void popAttributesAndTransform();
    void concat(const Mat4& m);
    void endMotion();
    std::shared_ptr<ShaderBinding> bindShader(const std::string& name, ParamList& params);
    void warnOnce(const std::string& what);
    MotionTransform objectToCamera() const;

    Diagnostics& diag_;
    FrameCallback onFrame_;
    RibParser* parser_ = nullptr;
    std::shared_ptr<ProceduralHost> procedurals_;
    std::unique_ptr<State> s_;
    AttributesPtr attrs_;
    int framesRendered_ = 0;
    std::vector<std::string> warned_;
};

}  // namespace reyes
