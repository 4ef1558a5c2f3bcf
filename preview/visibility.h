// The G-buffer by rasterisation (book §5.4 step 1): the trace scene's triangles drawn through
// the camera on the GPU, each pixel centre keeping which triangle it sees and where on it
// (barycentrics), for the renderer to shade (a visibility buffer).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "preview/preview.h"

namespace preview {

/// World-space triangles, three corners each, with the ids the renderer knows them by.
struct TriangleSoup {
    std::vector<Vec3> P;               ///< 3 per triangle
    std::vector<uint32_t> mesh, triangle;  ///< per triangle
};

struct VisibleTriangle {
    static constexpr uint32_t kNone = 0xffffffffu;
    uint32_t mesh = kNone, triangle = kNone;  ///< kNone: nothing seen
    float b1 = 0, b2 = 0;  ///< P = (1 - b1 - b2) P0 + b1 P1 + b2 P2
};

class GlVisibility {
  public:
    /// Null with `why` when no GL context can be made.
    static std::unique_ptr<GlVisibility> create(std::string* why);
    virtual ~GlVisibility() = default;
    virtual std::string name() const = 0;
    virtual void setTriangles(const TriangleSoup& soup) = 0;
    /// The triangle seen through each pixel centre of `view`, row by row from the top; `far`
    /// bounds the depth range (beyond the scene).
    virtual void render(const View& view, float far, std::vector<VisibleTriangle>& out) = 0;
};

}  // namespace preview
