// The front door for geometry: one table (table.cpp) names every RIB primitive and the builder
// that turns its request into a primitive. Builders
// take the motion samples as the parser gave them (one sample outside a motion block) and read
// the arguments by name; each ends the file of this folder that implements its primitive
// (quadrics.cpp, polygons.cpp, ...). Adding a primitive is one file (its implementation and
// builder) and one row.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "reyes/attributes.h"
#include "reyes/frame.h"
#include "reyes/math.h"
#include "ribparse/request.h"

namespace reyes {

/// What a builder may do to the scene: read the attributes, add its primitive, warn.
class GeometrySink {
  public:
    virtual ~GeometrySink() = default;
    virtual const Attributes& attributes() const = 0;
    /// Adds the primitive with the current attributes, or with `own` (the current ones
    /// changed for this primitive alone).
    virtual void add(std::shared_ptr<const PrimitiveFactory> factory,
                     std::shared_ptr<const Attributes> own = nullptr) = 0;
    virtual void warnOnce(const std::string& what) = 0;
    virtual Diagnostics& diagnostics() = 0;
    /// Where the request came from (builders set it to their request's place).
    virtual void setLocation(const SourceLoc& loc) = 0;
    virtual const SourceLoc& location() const = 0;
    virtual int colorSamples() const = 0;
};

/// One geometric request's motion samples, with its arguments by name.
class GeometrySamples {
  public:
    GeometrySamples(const std::vector<Request>& samples, const std::vector<float>& times)
        : samples_(samples), times_(times) {}
    size_t count() const { return samples_.size(); }
    const Request& first() const { return samples_.front(); }
    const Request& sample(size_t k) const { return samples_[k]; }
    const std::vector<Request>& all() const { return samples_; }
    /// The shutter times of the samples ({0} outside a motion block).
    const std::vector<float>& times() const { return times_; }
    const std::string& name() const { return first().name; }
    /// Argument `name` of sample `k`, by RISpec's name (ribparse/request_args.h; an empty
    /// argument for a name the request does not have).
    const Arg& arg(const char* name, size_t k = 0) const;
    /// Every sample's positions: "P", else "Pw" divided by w.
    std::vector<std::vector<Vec3>> positions() const;

  private:
    const std::vector<Request>& samples_;
    const std::vector<float>& times_;
};

using GeometryBuilder = void (*)(GeometrySink& sink, const GeometrySamples& samples);

struct GeometryType {
    const char* name;
    GeometryBuilder build;
};

/// The table's row for a request name, or null when it is not a primitive.
const GeometryType* findGeometry(const std::string& name);
const std::vector<GeometryType>& geometryTypes();

/// A point list's positions: "P", else "Pw" divided by w.
std::vector<Vec3> positionsOf(const ParamList& params);

// The builders, each at the end of its primitive's implementation file.
void buildQuadric(GeometrySink& sink, const GeometrySamples& samples);          // quadrics.cpp
void buildPolygons(GeometrySink& sink, const GeometrySamples& samples);         // polygons.cpp
void buildPatchMesh(GeometrySink& sink, const GeometrySamples& samples);        // patches.cpp
void buildNuPatch(GeometrySink& sink, const GeometrySamples& samples);          // nurbs.cpp
void buildSubdivisionMesh(GeometrySink& sink, const GeometrySamples& samples);  // subdiv.cpp
void buildCurves(GeometrySink& sink, const GeometrySamples& samples);           // curves.cpp
void buildPoints(GeometrySink& sink, const GeometrySamples& samples);           // curves.cpp
void buildBlobby(GeometrySink& sink, const GeometrySamples& samples);           // blobby.cpp

}  // namespace reyes
