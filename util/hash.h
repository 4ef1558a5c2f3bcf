// Hashes that seed and key everything random or ordered in the renderer. Results depend only on
// their inputs, never on threads or addresses: renders are deterministic for a fixed seed.
#pragma once

#include <cstdint>
#include <string_view>

namespace reyes {

/// A 32-bit integer hash with good avalanche (Chris Wellons' lowbias32).
inline uint32_t hash32(uint32_t h) {
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return h;
}

/// 24 bits of `bits` as a float in [0, 1).
inline float unitFloat(uint32_t bits) {
    return float(bits >> 8) * (1.0f / 16777216.0f);
}

/// A child's 64-bit key from its parent's (boost's hash_combine step, then MurmurHash3's
/// finaliser): the keys that order and seed split and diced pieces.
inline uint64_t mixKey(uint64_t parent, uint64_t child) {
    uint64_t h = parent ^ (child + 0x9e3779b97f4a7c15ull + (parent << 6) + (parent >> 2));
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    return h;
}

/// FNV-1a's published 64-bit offset basis.
constexpr uint64_t kFnv1aBasis = 14695981039346656037ull;
/// The basis the renderer's keys start from (scene keys in cache files, call-cache file names):
/// FNV-1a's basis one digit short, as the first versions wrote it. Any odd basis hashes as
/// well; this one is kept so that cache files written before stay valid.
constexpr uint64_t kKeyBasis = 1469598103934665603ull;

/// FNV-1a over `bytes`, continuing from `h` (names, settings and scene contents as keys).
inline uint64_t fnv1a(std::string_view bytes, uint64_t h = kKeyBasis) {
    for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
    return h;
}

}  // namespace reyes
