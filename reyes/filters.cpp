#include "filters.h"

#include <cmath>

#include "util/constants.h"

namespace reyes {

namespace {

// 1D and radial kernels on a support of half-width `h`; x is the offset.
float catmullRom(float r) {
    // RISpec RiCatmullRomFilter (radius 2 in its own units).
    r = std::fabs(r);
    float r2 = r * r;
    if (r >= 2) return 0;
    if (r < 1) return (3 * r * r2 - 5 * r2 + 2) * 0.5f;
    return (-r * r2 + 5 * r2 - 8 * r + 4) * 0.5f;
}

float mitchell(float x) {
    // Mitchell-Netravali, B = C = 1/3, support [-2, 2].
    const float B = 1.0f / 3, C = 1.0f / 3;
    x = std::fabs(x);
    float x2 = x * x, x3 = x2 * x;
    if (x < 1) return ((12 - 9 * B - 6 * C) * x3 + (-18 + 12 * B + 6 * C) * x2 + (6 - 2 * B)) / 6;
    if (x < 2)
        return ((-B - 6 * C) * x3 + (6 * B + 30 * C) * x2 + (-12 * B - 48 * C) * x +
                (8 * B + 24 * C)) /
               6;
    return 0;
}

float blackmanHarris(float x, float width) {
    // Over the full width, centred.
    float t = (x / width) + 0.5f;
    if (t < 0 || t > 1) return 0;
    const float a0 = 0.35875f, a1 = 0.48829f, a2 = 0.14128f, a3 = 0.01168f;
    return a0 - a1 * std::cos(2 * kPi * t) + a2 * std::cos(4 * kPi * t) -
           a3 * std::cos(6 * kPi * t);
}

float sinc(float x) {
    if (x == 0) return 1;
    x *= kPi;
    return std::sin(x) / x;
}

}  // namespace

bool PixelFilter::set(const std::string& name, float xw, float yw) {
    std::string n = name;
    separable_ = false;
    if (n.rfind("separable-", 0) == 0) {
        separable_ = true;
        n = n.substr(10);
    }
    if (n == "box")
        kind_ = Kind::Box;
    else if (n == "triangle")
        kind_ = Kind::Triangle;
    else if (n == "catmull-rom")
        kind_ = Kind::CatmullRom;
    else if (n == "gaussian")
        kind_ = Kind::Gaussian;
    else if (n == "sinc")
        kind_ = Kind::Sinc;
    else if (n == "mitchell")
        kind_ = Kind::Mitchell;
    else if (n == "blackman-harris")
        kind_ = Kind::BlackmanHarris;
    else if (n == "disk")
        kind_ = Kind::Disk;
    else
        return false;
    // RISpec's box, triangle, gaussian and sinc are separable by definition.
    if (kind_ == Kind::Box || kind_ == Kind::Triangle || kind_ == Kind::Sinc ||
        kind_ == Kind::BlackmanHarris)
        separable_ = true;
    xw_ = std::max(xw, 1e-3f);
    yw_ = std::max(yw, 1e-3f);
    name_ = name;
    tabulate(tableX_, xw_);
    tabulate(tableY_, yw_);
    return true;
}

void PixelFilter::tabulate(std::vector<float>& table, float width) const {
    table.clear();
    if (kind_ == Kind::Box || kind_ == Kind::Disk) return;  // constant: no table
    // The kernels are even: the table covers |x| in [0, h].
    const float h = 0.5f * width;
    table.resize(size_t(kTableSize) + 1);
    for (int i = 0; i <= kTableSize; ++i) table[size_t(i)] = factor(h * float(i) / float(kTableSize), width);
}

bool PixelFilter::factorizes() const {
    switch (kind_) {
        case Kind::Box:
        case Kind::Triangle:
        case Kind::Gaussian:
        case Kind::Sinc:
        case Kind::BlackmanHarris:
            return true;
        case Kind::CatmullRom:
        case Kind::Mitchell:
            return separable_;
        case Kind::Disk:
            return false;
    }
    return false;
}

float PixelFilter::factor(float x, float width) const {
    float h = 0.5f * width;
    if (std::fabs(x) > h) return 0;
    switch (kind_) {
        case Kind::Box:
            return 1;
        case Kind::Triangle:
            return 1 - std::fabs(x) / h;
        case Kind::Gaussian: {
            float u = x / h;
            return std::exp(-2.0f * u * u);
        }
        case Kind::Sinc:
            return sinc(x);
        case Kind::CatmullRom:
            return catmullRom(x);
        case Kind::Mitchell:
            return mitchell(x);
        case Kind::BlackmanHarris:
            return blackmanHarris(x, width);
        case Kind::Disk:
            return 1;
    }
    return 0;
}

float PixelFilter::operator()(float x, float y) const {
    float hx = 0.5f * xw_, hy = 0.5f * yw_;
    if (std::fabs(x) > hx || std::fabs(y) > hy) return 0;
    switch (kind_) {
        case Kind::Box:
            return 1;
        case Kind::Triangle:
            return (1 - std::fabs(x) / hx) * (1 - std::fabs(y) / hy);
        case Kind::Gaussian: {
            // RISpec: exp(-2 (x'^2 + y'^2)) with x' = 2x / xwidth.
            float u = x / hx, v = y / hy;
            return std::exp(-2.0f * (u * u + v * v));
        }
        case Kind::Sinc:
            return sinc(x) * sinc(y);
        case Kind::CatmullRom:
            // RISpec: in pixels, radius 2, windowed by the width (4 x 4 covers it all).
            if (separable_) return catmullRom(x) * catmullRom(y);
            return catmullRom(std::sqrt(x * x + y * y));
        case Kind::Mitchell:
            if (separable_) return mitchell(x) * mitchell(y);
            return mitchell(std::sqrt(x * x + y * y));
        case Kind::BlackmanHarris:
            return blackmanHarris(x, xw_) * blackmanHarris(y, yw_);
        case Kind::Disk: {
            float u = x / hx, v = y / hy;
            return u * u + v * v <= 1 ? 1.0f : 0.0f;
        }
    }
    return 0;
}

}  // namespace reyes
