#include "camera.h"

#include <algorithm>
#include <cmath>

namespace reyes {

Camera::Camera(const RenderOptions& o, const MotionTransform& worldToCamera)
    : worldToCamera_(worldToCamera) {
    xres_ = std::max(1, o.xres);
    yres_ = std::max(1, o.yres);
    perspective_ = o.projection == ProjectionType::Perspective;
    focal_ =
        perspective_ ? 1.0f / std::tan(radians(std::clamp(o.fov, 1e-3f, 179.9f)) * 0.5f) : 1.0f;
    o.effectiveScreenWindow(screen_);
    sx_ = float(xres_) / (screen_[1] - screen_[0]);
    sy_ = float(yres_) / (screen_[3] - screen_[2]);
    hither_ = std::max(o.hither, 1e-6f);
    yon_ = o.yon;
    open_ = o.shutterOpen;
    close_ = std::max(o.shutterClose, o.shutterOpen);
    cropX0 = int(std::ceil(float(xres_) * o.crop[0] - 0.5f));
    cropX1 = int(std::ceil(float(xres_) * o.crop[1] - 0.5f));
    cropY0 = int(std::ceil(float(yres_) * o.crop[2] - 0.5f));
    cropY1 = int(std::ceil(float(yres_) * o.crop[3] - 0.5f));
    cropX0 = std::clamp(cropX0, 0, xres_);
    cropX1 = std::clamp(cropX1, cropX0, xres_);
    cropY0 = std::clamp(cropY0, 0, yres_);
    cropY1 = std::clamp(cropY1, cropY0, yres_);
    // Thin lens: screen offset = focal * lens * (1/D - 1/z) (see cocScale), lens radius
    // focallength / (2 fstop).
    dof_ = perspective_ && o.fstop < 1e30f && o.focalLength < 1e30f && o.focalDistance < 1e30f &&
           o.fstop > 0 && o.focalLength > 0 && o.focalDistance > 0;
    if (dof_) {
        focusDistance_ = o.focalDistance;
        float lensRadius = o.focalLength / (2.0f * o.fstop);
        lensRaster_ = lensRadius * focal_ * sx_;
    }
}

float Camera::maxCoc(float zmin, float zmax) const {
    if (!dof_) return 0;
    zmin = std::max(zmin, hither_);
    zmax = std::max(zmax, zmin);
    return std::max(std::fabs(cocScale(zmin)), std::fabs(cocScale(zmax)));
}

bool Camera::outsideFrustum(const Vec3* p, size_t n, float margin) const {
    if (dof_ || n == 0) return false;
    // The frustum's sides in screen units, from the crop window and the margin.
    float left = screen_[0] + (float(cropX0) - margin) / sx_;
    float right = screen_[0] + (float(cropX1) + margin) / sx_;
    float top = screen_[3] - (float(cropY0) - margin) / sy_;
    float bottom = screen_[3] - (float(cropY1) + margin) / sy_;
    // Perspective: a side is the plane focal x = side z through the eye; orthographic: x = side.
    bool outL = true, outR = true, outB = true, outT = true;
    for (size_t i = 0; i < n; ++i) {
        float w = perspective_ ? p[i].z : 1.0f;
        float x = perspective_ ? focal_ * p[i].x : p[i].x;
        float y = perspective_ ? focal_ * p[i].y : p[i].y;
        outL = outL && x < left * w;
        outR = outR && x > right * w;
        outB = outB && y < bottom * w;
        outT = outT && y > top * w;
        if (!(outL || outR || outB || outT)) return false;
    }
    return true;
}

Mat4 Camera::cameraToScreen() const {
    Mat4 m(1.0f);
    if (perspective_) {
        // x' = focal x / z, y' = focal y / z, and depth z' = yon (z - hither) / ((yon - hither) z):
        // 0 at the near clipping plane, 1 at the far one (PRMan's screen depth). Keeping z'
        // = z instead made the matrix singular, and transform("NDC", P) NaN everywhere.
        const double near = hither_, far = std::max(double(yon_), near * (1 + 1e-6));
        const double a = far / (far - near);
        m = Mat4(0.0f);
        m[0][0] = focal_;
        m[1][1] = focal_;
        m[2][2] = float(a);
        m[3][2] = float(-a * near);
        m[2][3] = 1;
    }
    return m;
}

Mat4 Camera::screenToRaster() const {
    Mat4 m(1.0f);
    m[0][0] = sx_;
    m[1][1] = -sy_;
    m[3][0] = -screen_[0] * sx_;
    m[3][1] = screen_[3] * sy_;
    return m;
}

}  // namespace reyes
