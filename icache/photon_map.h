// Photon maps (book §4.3.3, Jensen [Jen01]): the photons a photon pass stored on diffuse
// surfaces, in a balanced kd-tree for the radiance estimate (§4.3.3.2) from the N_p nearest,
// and their files. Flux is in the renderer's light units: the estimate sum(dPhi) / (pi r^2)
// is what diffuse() returns for the same light, so a matte surface's radiance is Cs times it.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <shared_mutex>
#include <string>
#include <unordered_map>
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
    /// Photons whose `bounces` is above this are left out (light of deeper bounces).
    uint32_t maxBounces = 0xffffffffu;
};

struct Estimate {
    Vec3 E{0.0f};         ///< sum of weighted flux / (pi r^2)
    Vec3 indirect{0.0f};  ///< the same of the photons that left a surface before (bounces > 0)
    float radius = 0;     ///< r, the distance to the farthest photon gathered (0: none)
    int photons = 0;      ///< how many counted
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

/// The cached radiance estimate (book §4.3.3.4): an irradiance cache over a global map's
/// estimates, filled lazily where final gathering asks. A record's distance to surfaces R_i is
/// the estimate's search radius r and the accuracy a = 0.5, so it answers within r / 2 of
/// where it was made (Ward's weight 1 / (d / R_i + sqrt(1 - n . n_i)) above 1 / a). Records
/// carry their maker's tag: a lookup sees those `visible` accepts, so what it answers does not
/// depend on which thread made what first. Safe for concurrent lookups and inserts.
class EstimateCache {
  public:
    struct Entry {
        Vec3 P, N;
        Vec3 E, indirect;
        float radius;
        uint32_t owner;
    };
    /// `cell`: the spatial hash's cell size (about the map's typical search radius).
    explicit EstimateCache(float cell, float accuracy = 0.5f)
        : cell_(cell > 0 ? cell : 1.0f), accuracy_(accuracy) {}
    /// The interpolated estimate at (p, n) from the visible entries that reach it (false:
    /// none does).
    bool lookup(const Vec3& p, const Vec3& n, const std::function<bool(uint32_t owner)>& visible,
                Estimate& out) const;
    void insert(const Entry& e);
    size_t size() const;

  private:
    uint64_t key(int x, int y, int z) const;
    float cell_, accuracy_;
    // Each cell holds a copy of every entry that reaches into it: a lookup reads one run. The
    // cells are spread over shards, each with its own lock, so that threads reading apart do
    // not contend for one.
    static constexpr size_t kShards = 64;
    struct alignas(64) Shard {
        mutable std::shared_mutex mutex;
        std::unordered_map<uint64_t, std::vector<Entry>> cells;
    };
    Shard shards_[kShards];
    std::atomic<size_t> entries_{0};
    Shard& shardOf(uint64_t key) const {
        return const_cast<Shard&>(shards_[(key * 0x9e3779b97f4a7c15ull) >> 58]);
    }
};

/// A cell size for a map's EstimateCache: the median search radius of `count`-photon
/// estimates at a few of its photons.
float typicalRadius(const PhotonMap& map, int count);

}  // namespace icache
