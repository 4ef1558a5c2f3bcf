// The irradiance records of a shot (temporal caching, book chapter 6; docs/temporal.md): every
// record the shot's frames made, each in the world of the frame it was born in and tagged with
// the surface (primitive) it lies on, and for each frame where those surfaces are, so that a
// record made on a moving object follows it. A record pass fills it frame by frame in frame
// order; the frames then render from it in any order, in this process or others (the shot
// cache file).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "icache/cache.h"
#include "reyes/math.h"

namespace reyes {

/// What a record pass did in one frame (--stats "temporal.frame.N.*").
struct ShotFrameCounts {
    int64_t made = 0;      ///< records born in the frame
    int64_t reused = 0;    ///< records of earlier frames valid in it
    int64_t expired = 0;   ///< valid in the frame before, not in this one
    int64_t replaced = 0;  ///< of those, replaced by a record made here (eq. 6.7's partner)
    int64_t deleted = 0;   ///< of those, with nothing made in their place (§6.5)
};

class ShotCache {
  public:
    icache::TemporalSettings settings;

    struct Frame {
        uint64_t worldKey = 0;
        /// Each surface's object-to-world transformation at shutter open, by its tag.
        std::map<uint32_t, Mat4> surfaces;
        ShotFrameCounts counts;
    };

    bool empty() const { return frames_.empty(); }
    bool has(int frame) const { return frames_.count(frame) != 0; }
    const Frame* frame(int frame) const;
    const std::map<int, Frame>& frames() const { return frames_; }
    /// The recorded frame before `frame`; false when there is none.
    bool previous(int frame, int& out) const;
    /// Starts frame `frame` of the record pass (frames in increasing order).
    void beginFrame(int frame, uint64_t worldKey, std::map<uint32_t, Mat4> surfaces);

    std::vector<icache::Record>& records() { return records_; }
    const std::vector<icache::Record>& records() const { return records_; }

    /// How record `r` moved from its birth frame to frame `t` (identity on a static
    /// surface or none); false where its surface is not in frame t.
    bool motion(const icache::Record& r, int t, Mat4& out) const;
    /// Whether surface `tag` is not where it was at frame `from` at frame `to` (or is in
    /// only one of them).
    bool surfaceMoved(uint32_t tag, int from, int to) const;
    /// Record `r` carried by `motion` (its position, normal and gradients).
    static icache::Record carried(const icache::Record& r, const Mat4& motion);
    /// The rotation part of a motion (what normals and gradients turn by).
    static glm::mat3 rotationOf(const Mat4& motion);

    /// Inserts into `cache` the records valid at frame `t` (eq. 6.4-6.5), carried there, as
    /// seen by every tile (`owner`). Returns how many.
    size_t fill(icache::Cache& cache, int t, uint32_t owner) const;

    /// After frame t's records are made (those of `cache` born at t): adds them, and gives
    /// the records that expire at t their replacement's interpolated gradients (eq. 6.7,
    /// with "interpolated" gradients) or counts them deleted (§6.5); a deleted one's
    /// gradients then lead to what the others give at its place at t, read at `smoothing`
    /// (the frames' final pass's).
    void endFrame(int t, const icache::Cache& cache, float smoothing = 1.0f);

    /// Records made at points another surface hid from the camera (the depth test lets such
    /// points through along silhouettes): by their index, the occluder's tag. Only the
    /// record pass keeps this (it runs in one process, frames in order).
    std::map<size_t, uint32_t>& hidden() { return hidden_; }
    /// Ends record `index` at frame t (it is not used there or after): its tau raised so
    /// that eq. 6.4 ends it there, which the frames read from the shot file as they read
    /// any lifespan. A record that ends at t already keeps its tau.
    void endAt(size_t index, int t);

    /// The shot cache file: versioned, checksummed, with the world key of every frame.
    bool save(const std::string& path, std::string* error) const;
    bool load(const std::string& path, std::string* error);

  private:
    std::map<int, Frame> frames_;
    std::vector<icache::Record> records_;
    std::map<size_t, uint32_t> hidden_;
};

}  // namespace reyes
