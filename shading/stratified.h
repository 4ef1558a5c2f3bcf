// Per-point random numbers that do not depend on threads or grid order: a hash of the point's
// position seeds a Cranley-Patterson rotation of a Hammersley set, so the samples of one point
// are stratified and the same whoever shades it. Used by the shadeops that sample (gather)
// and by the renderer's ray services (occlusion, area lights, hemispheres).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <glm/glm.hpp>

#include "util/hash.h"

namespace reyes {

inline float radicalInverse2(uint32_t i) {
    i = (i << 16) | (i >> 16);
    i = ((i & 0x00ff00ffu) << 8) | ((i & 0xff00ff00u) >> 8);
    i = ((i & 0x0f0f0f0fu) << 4) | ((i & 0xf0f0f0f0u) >> 4);
    i = ((i & 0x33333333u) << 2) | ((i & 0xccccccccu) >> 2);
    i = ((i & 0x55555555u) << 1) | ((i & 0xaaaaaaaau) >> 1);
    return unitFloat(i);
}

/// A seed from a point's position and a salt.
inline uint32_t pointSeed(const glm::vec3& p, uint32_t salt) {
    uint32_t bits[3];
    std::memcpy(bits, &p.x, sizeof bits);
    return hash32(bits[0] ^ hash32(bits[1] ^ hash32(bits[2] ^ hash32(salt + 0x9e3779b9u))));
}

/// Sample k of `count` in [0, 1)^2: the Hammersley set rotated by `seed`.
inline void stratified2D(uint32_t seed, int k, int count, float& u1, float& u2) {
    const float r1 = unitFloat(hash32(seed)), r2 = unitFloat(hash32(seed ^ 0x68bc21ebu));
    u1 = (float(k) + 0.5f) / float(count > 0 ? count : 1) + r1;
    u2 = radicalInverse2(uint32_t(k)) + r2;
    u1 -= std::floor(u1);
    u2 -= std::floor(u2);
}

}  // namespace reyes
