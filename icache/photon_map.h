// Photon maps (book §4.3.3, Jensen [Jen01]): the photons a photon pass stored on diffuse
// surfaces, in a balanced kd-tree for the radiance estimate (§4.3.3.2) from the N_p nearest,
// and their files. Flux is in the renderer's light units: the estimate sum(dPhi) / (pi r^2)
// is what diffuse() returns for the same light, so a matte surface's radiance is Cs times it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "icache/record.h"

namespace icache {

struct Photon {
    Vec3 P{0.0f};
    Vec3 power{0.0f};      ///< its flux
    Vec3 dir{0.0f};        ///< unit, the way it travelled (towards the surface)
    Vec3 N{0.0f};          ///< the surface's normal where it was stored, facing the photon
    uint32_t bounces = 0;  ///< surfaces it left before this one (0: straight from the light)
};

/// How photons within the search radius count (§4.3.3.2 and [Jen01] §7.2).
enum class PhotonFilter : uint8_t {
    Box,           ///< each the same
    Cone,          ///< w = 1 - d / (k r), k = 1, normalised by 1 - 2 / (3k)
    Epanechnikov,  ///< w = 1 - d^2 / r^2, normalised by 1/2
};

struct EstimateRequest {
    int count = 100;            ///< N_p, the nearest photons to gather
    float maxDistance = 1e30f;  ///< the search radius cannot exceed it
    PhotonFilter filter = PhotonFilter::Box;
    /// Photons whose `bounces` is below this are left out (1: indirect light alone).
    uint32_t minBounces = 0;
};

struct Estimate {
    Vec3 E{0.0f};      ///< sum of weighted flux / (pi r^2)
    float radius = 0;  ///< r, the distance to the farthest photon gathered (0: none)
    int photons = 0;   ///< how many counted
};

class PhotonMap {
  public:
    void add(const Photon& p) { photons_.push_back(p); }
    void add(const std::vector<Photon>& ps) {
        photons_.insert(photons_.end(), ps.begin(), ps.end());
    }
    /// Reorders the photons into a balanced kd-tree (median splits, widest axis first); call
    /// once after the last add() and before estimate().
    void build();
    size_t size() const { return photons_.size(); }
    bool empty() const { return photons_.empty(); }
    const Photon& photon(size_t i) const { return photons_[i]; }

    /// The irradiance at p on a surface of unit normal n from the nearest photons that
    /// arrived on its front (dir . n < 0) and were stored on a surface facing the same way.
    Estimate estimate(const Vec3& p, const Vec3& n, const EstimateRequest& request) const;
    /// The indices of the `count` photons nearest p within maxDistance, nearest first.
    void nearest(const Vec3& p, int count, float maxDistance, std::vector<uint32_t>& out) const;

    /// Files: magic, version, count, the emitting pass's photon count, CRC-32 of the body,
    /// then the photons (little-endian floats). Written whole or not at all.
    bool save(const std::string& path, std::string* error = nullptr) const;
    /// Refuses (false, `error` says why) a file that is not a photon map, of another version,
    /// short, or damaged anywhere; the map is unchanged then.
    bool load(const std::string& path, std::string* error = nullptr);

    uint64_t emitted = 0;  ///< photons the lights emitted to make this map
    /// Bounds and summed flux, for `photonmap info`.
    Vec3 lower() const;
    Vec3 upper() const;
    Vec3 totalPower() const;
    size_t memoryBytes() const { return photons_.capacity() * sizeof(Photon) + splits_.capacity(); }

  private:
    void buildRange(size_t lo, size_t hi);
    std::vector<Photon> photons_;
    std::vector<uint8_t> splits_;  ///< the split axis of the node at each range's median
};

}  // namespace icache
