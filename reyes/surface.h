// The split/dice contract of REYES (after Aqsis newcore): a Surface bounds itself and, under a
// TessellationContext, either splits into smaller surfaces or dices into a grid.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "reyes/attributes.h"
#include "reyes/math.h"

namespace reyes {

struct DicedGrid;
struct FramePrimitive;
struct PrimitiveContext;

/// What a surface needs to know to decide between splitting and dicing, and where it puts
/// the results. Sizes are judged at shutter open, in raster space.
class TessellationContext {
public:
    virtual ~TessellationContext() = default;
    /// Raster x, y and camera-space depth z of an object-space point at shutter open.
    virtual Vec3 toRaster(const Vec3& objectP) const = 0;
    /// Nearest depth that can be projected (the eye plane test uses it).
    virtual float hither() const = 0;
    /// Raster length of one micropolygon edge: sqrt(ShadingRate).
    virtual float micropolygonLength() const = 0;
    /// The length of a polyline of object-space points in the units of micropolygonLength()
    /// (raster pixels through toRaster() by default); negative when it cannot be measured
    /// (it crosses the eye plane).
    virtual float measure(const Vec3* objectP, size_t n) const;
    /// Most micropolygons in one grid (Option "limits" "gridsize").
    virtual int gridSize() const = 0;
    /// The attributes of the primitive being tessellated.
    virtual const Attributes& attributes() const = 0;
    /// The primitive being tessellated: what a procedural expands within.
    virtual const PrimitiveContext& primitive() const = 0;
    virtual void push(std::unique_ptr<class Surface> split) = 0;
    virtual void push(std::unique_ptr<DicedGrid> diced) = 0;
    /// Primitives a procedural made: rendered like those of the scene, from this bucket on.
    virtual void push(std::vector<FramePrimitive> expanded) = 0;
};

class Surface {
public:
    virtual ~Surface() = default;
    /// Object-space bound over every deformation key, without displacement.
    virtual Bound3 bound() const = 0;
    /// Splits into smaller surfaces or dices into a grid, pushing the results into `ctx`.
    virtual void tessellate(TessellationContext& ctx) const = 0;
    /// How often this surface's ancestors were split (to stop runaway splitting).
    int depth = 0;
};

/// One named primitive variable on a grid: `components` floats per vertex (or once, when
/// uniform), as its declaration says.
struct GridVar {
    std::string name;
    TypeDecl decl;
    int components = 1;
    bool uniform = false;  ///< one value for the whole grid
    std::vector<float> values;
    std::vector<std::string> strings;  ///< for string variables
};

/// A diced grid before shading: (nu+1) x (nv+1) vertices in object space, at every deformation
/// key, with the surface parameters and the primitive variables interpolated onto it.
struct DicedGrid {
    int nu = 0, nv = 0;
    size_t count() const { return size_t(nu + 1) * size_t(nv + 1); }
    size_t index(int i, int j) const { return size_t(j) * size_t(nu + 1) + size_t(i); }

    std::vector<float> keyTimes;          ///< deformation key times (one key: static)
    std::vector<std::vector<Vec3>> P;     ///< object-space positions per key
    std::vector<Vec3> Ng;                 ///< geometric normal at key 0 (unnormalised; may be 0)
    std::vector<Vec3> dPdu, dPdv;         ///< at key 0
    std::vector<float> u, v;              ///< surface parameters
    float du = 0, dv = 0;                 ///< parameter step across and down the grid
    bool hasN = false;                    ///< N given as a primitive variable
    std::vector<Vec3> N;                  ///< object-space, when hasN
    std::vector<float> s, t;              ///< texture coordinates
    std::vector<Vec3> Cs, Os;             ///< empty: the attribute values
    std::vector<GridVar> vars;            ///< other primitive variables
    bool uniformColor = false;
    bool trimmable = false;               ///< the attribute trim curves cut it (NuPatch)
    std::vector<uint8_t> skip;            ///< per micropolygon: 1 to leave out (empty: none)
    std::vector<Vec2> disk;               ///< per vertex: position in a point's disk (Points)
};

}  // namespace reyes
