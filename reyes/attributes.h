// The attribute state of geometry (RISpec 3.2 §4.2): shaders, lights, colours, shading
// rate, sidedness, orientation, bases, displacement bounds, trim curves, user attributes.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "reyes/math.h"
#include "ribparse/params.h"
#include "util/diagnostics.h"

namespace reyes {

/// A shader as the RIB names it: name, parameters, and its coordinate system ("shader" space:
/// the current coordinate system when it was declared) as a transformation to camera space.
struct ShaderBinding {
    std::string name;
    ParamList params;
    MotionTransform shaderToCamera;
    SourceLoc loc;
    /// A shader group (PRMan's ShaderLayer): its layers in order, each bound on its own, and
    /// the connections from an output of one layer to an input (a parameter or a global such
    /// as Cs) of a later one. The group runs its layers in turn on each grid; `name` is then
    /// the last layer's.
    struct Layer {
        std::string handle;
        std::shared_ptr<const ShaderBinding> binding;
    };
    struct Connection {
        std::string fromLayer, fromVariable, toLayer, toVariable;
    };
    std::vector<Layer> layers;
    std::vector<Connection> connections;
};
using ShaderBindingPtr = std::shared_ptr<const ShaderBinding>;

/// TrimCurve: loops of NURBS curves in (u, v) of the NuPatch they trim.
struct TrimLoops {
    std::vector<int> ncurves, order, n;
    std::vector<float> knot, min, max, u, v, w;
    bool empty() const { return ncurves.empty(); }
};

std::array<float, 16> bezierBasis();

struct Attributes {
    Vec3 color{1.0f};
    Vec3 opacity{1.0f};
    ShaderBindingPtr surface, displacement, atmosphere, interior, exterior;
    ShaderBindingPtr areaLight;  ///< set when this geometry is an area light's shape
    std::vector<int> lights;     ///< indices of the lights that are on, sorted
    float shadingRate = 1;
    /// Level of detail (RISpec §4.4): Detail's box (its corners in world space) and the
    /// DetailRange this representation is drawn in.
    std::vector<Vec3> detailCorners;
    bool hasDetailRange = false;
    float detailRange[4] = {0, 0, 1e38f, 1e38f};
    /// ShadingInterpolation "smooth" (Gouraud) by default, as Aqsis 1.8 does: flat micropolygons
    /// put a staircase of about an eighth of a pixel's change into every pixel.
    bool smoothShading = true;
    int sides = 2;
    /// The CSG solid ("primitive" node of FrameScene::csg) whose boundary this surface is, or -1.
    int csgSolid = -1;
    /// The current orientation (RISpec Orientation/ReverseOrientation), resolved when it was
    /// set: "outside" and "inside" take the handedness of the transformation of that moment.
    /// Camera space is left-handed, so the default ("outside" at the start) is left-handed.
    bool orientationLeftHanded = true;
    bool matte = false;
    float displacementBound = 0;
    std::string displacementSpace = "object";
    std::string name;
    /// Basis matrices, row-major as RISpec writes them (weights = [t^3 t^2 t 1] * M).
    std::array<float, 16> ubasis = bezierBasis(), vbasis = bezierBasis();
    int ustep = 3, vstep = 3;
    std::shared_ptr<const TrimLoops> trims;
    std::string trimSense = "inside";
    float textureCoords[8] = {0, 0, 1, 0, 0, 1, 1, 1};
    bool visibleToCamera = true, visibleToTrace = true, visibleToTransmission = true;
    /// PRMan's "visibility" "diffuse" and "specular": the trace scene has one kind of ray, so
    /// visibleToTrace is their or.
    bool visibleToDiffuse = true, visibleToSpecular = true;
    /// Attribute "visibility" "int indirect": seen by indirectdiffuse()'s hemisphere rays.
    /// Curves default to unseen (hair, fur and grass: book §3.2.4), everything else to seen.
    bool visibleToIndirect = true;
    bool indirectSet = false;  ///< the attribute was given
    /// Hair (curves unseen by indirect rays): no part in making the irradiance cache (the
    /// visibility pass and the prepass leave it out); its lookups at the roots read the cache.
    bool hair = false;
    /// Attribute "visibility" "string transmission" ["Os"]: shadow rays are dimmed by the
    /// Opacity instead of stopped.
    bool transmissionOs = false;
    float traceTessellation = 0.05f;
    /// Every Attribute value, by "name:token".
    std::map<std::string, Param> values;

    /// True when normals carried from object space by the normal matrix (M^-T of dPdu x dPdv
    /// there) must be turned round to face the way the orientation says: when it is
    /// right-handed. The normal matrix keeps a mirrored surface's outside outside, as RISpec's
    /// rule does (a transformation with negative determinant toggles the handedness of the
    /// current space, and the orientation is compared with it): the image of a mirrored scene
    /// is the mirror image of the scene.
    bool flipNormals() const { return !orientationLeftHanded; }
    /// True when a cross product of camera-space derivatives (calculatenormal(P)) must be
    /// turned round: when the orientation differs from the handedness of object space, since
    /// (M a) x (M b) = det(M) M^-T (a x b).
    bool flipCameraCrossProducts(const Mat4& objectToCamera) const;
    /// The first string of Attribute value `name` ("photon:globalmap"), empty when unset.
    std::string stringValue(const char* name) const {
        auto it = values.find(name);
        return it != values.end() && !it->second.strings.empty() ? it->second.strings[0]
                                                                 : std::string();
    }
};
using AttributesPtr = std::shared_ptr<const Attributes>;

/// The standard bases of RISpec 3.2 (Basis names) and their steps; false for other names.
bool standardBasis(const std::string& name, std::array<float, 16>& basis, int& step);

}  // namespace reyes
