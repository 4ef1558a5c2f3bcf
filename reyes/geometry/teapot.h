// The data of PRMan's `Geometry "teapot"`: Newell's teapot as bicubic Bezier patches.
#pragma once

namespace reyes {

constexpr int kTeapotPointCount = 306;
constexpr int kTeapotPatchCount = 32;
/// Control points, object space: x in [-3, 3.525] (handle to spout), y in [-2, 2], z in
/// [0, 3.15] (bottom to the lid's knob).
extern const float kTeapotPoints[kTeapotPointCount][3];
/// Each patch's 16 control points (indices into kTeapotPoints), in Patch "bicubic" order.
extern const int kTeapotPatches[kTeapotPatchCount][16];

}  // namespace reyes
