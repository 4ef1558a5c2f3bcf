#include <algorithm>
#include <cmath>

#include "reyes/bucket_grid.h"
#include "reyes/frame_renderer.h"
#include "util/parallel.h"

namespace reyes {

// A conservative raster bound of a surface over the shutter and the lens; false if it cannot
// be seen (behind the eye, beyond yon, outside the image).
bool FrameRenderer::bound(const Surface& s, const PrimState& p, Box2& box, bool* straddles,
                          float* nearest) const {
    Bound3 ob = s.bound();
    if (ob.empty()) return false;
    ob.pad(p.displacementPad);
    // Sample the transformation along the shutter finely enough to follow rotations.
    std::vector<float> times;
    const MotionTransform& m = p.objectToCamera;
    if (!m.moving() || !camera_.moving()) {
        times.push_back(camera_.shutterOpen());
    } else {
        const int steps = 8;
        float t0 = camera_.shutterOpen(), t1 = camera_.shutterClose();
        for (int k = 0; k <= steps; ++k) times.push_back(t0 + (t1 - t0) * float(k) / float(steps));
        for (float t : m.times())
            if (t > t0 && t < t1) times.push_back(t);
    }
    float zmin = kInfinity, zmax = -kInfinity;
    box = Box2();
    bool straddle = false;
    std::vector<Vec3> corners;
    corners.reserve(8 * times.size());
    for (float t : times) {
        Mat4 M = m.at(t);
        for (int c = 0; c < 8; ++c) {
            Vec3 q = transformPoint(M, ob.corner(c));
            corners.push_back(q);
            zmin = std::min(zmin, q.z);
            zmax = std::max(zmax, q.z);
            if (q.z < camera_.eyePlane()) {
                straddle = true;
                continue;
            }
            box.extend(Vec2(camera_.toRaster(q)));
        }
    }
    if (m.moving() && camera_.moving()) {
        // Between samples a rotating corner bulges out of the chord: pad by the largest step.
        float pad = 0;
        Vec2 prev[8];
        for (size_t k = 0; k < times.size(); ++k) {
            Mat4 M = m.at(times[k]);
            for (int c = 0; c < 8; ++c) {
                Vec3 q = transformPoint(M, ob.corner(c));
                Vec2 r = q.z >= camera_.eyePlane() ? Vec2(camera_.toRaster(q)) : Vec2(0.0f);
                if (k > 0) pad = std::max(pad, glm::length(r - prev[c]));
                prev[c] = r;
            }
        }
        box.min -= Vec2(0.5f * pad);
        box.max += Vec2(0.5f * pad);
    }
    if (zmax < camera_.hither() || zmin > camera_.yon()) return false;
    if (nearest) *nearest = zmin;
    if (straddle) {
        // Crossing the eye plane: unless it lies beside the view, it may cover anything, and
        // splitting (up to the eyesplits limit) sorts it out.
        if (camera_.outsideFrustum(corners.data(), corners.size(), float(margin_) + 1.0f))
            return false;
        if (straddles) *straddles = true;
        box.min = Vec2(-kInfinity);
        box.max = Vec2(kInfinity);
        return true;
    }
    if (camera_.depthOfField()) {
        float r = camera_.maxCoc(zmin, zmax);
        box.min -= Vec2(r, r * camera_.cocAspect());
        box.max += Vec2(r, r * camera_.cocAspect());
    }
    return true;
}

bool FrameRenderer::bucketRange(const Box2& box, int& i0, int& j0, int& i1, int& j1) const {
    const BucketGrid grid{camera_.cropX0, camera_.cropY0, bw_, bh_, nbx_, nby_, margin_};
    return grid.range(box, i0, j0, i1, j1);
}

void FrameRenderer::place(Item item, const Bucket* current) {
    Box2 box;
    if (!bound(*item.surface, *item.prim, box, &item.straddles, &item.zmin)) {
        ++culled_;
        return;
    }
    item.box = box;
    if (item.straddles && item.eyeSplits > frame_.options.eyeSplits) {
        // Still across the eye plane after the eyesplits limit: left out, as RISpec allows.
        ++eyeCulled_;
        return;
    }
    int i0, j0, i1, j1;
    if (!bucketRange(box, i0, j0, i1, j1)) {
        ++culled_;
        return;
    }
    // Its first bucket, which is never before the current one (children lie inside parents).
    if (current) {
        i0 = std::max(i0, current->i);
        j0 = std::max(j0, current->j);
    }
    Bucket& b = *buckets_[size_t(j0) * size_t(nbx_) + size_t(i0)];
    std::lock_guard lock(b.mutex);
    b.queue.push_back(std::move(item));
}

// Rows of buckets that may be under way at once (the threads need a few to stay busy).
constexpr int kRowsAhead = 4;

void FrameRenderer::makeBuckets() {
    buckets_.clear();
    for (int j = 0; j < nby_; ++j)
        for (int i = 0; i < nbx_; ++i) {
            auto b = std::make_unique<Bucket>();
            b->i = i;
            b->j = j;
            b->x0 = camera_.cropX0 + i * bw_;
            b->y0 = camera_.cropY0 + j * bh_;
            b->x1 = std::min(b->x0 + bw_, camera_.cropX1);
            b->y1 = std::min(b->y0 + bh_, camera_.cropY1);
            // A row starts when the row kRowsAhead above it is done: at most that many
            // rows of the image are held on their way to the files.
            b->waiting = (i > 0) + (j > 0) + (i == 0 && j >= kRowsAhead);
            buckets_.push_back(std::move(b));
        }
}

// How much coarser than the shading rate the visibility pass dices (in area).
constexpr float kVisibilityRateScale = 4.0f;

// The TessellationContext of one surface being split or diced in a bucket.
class BucketTessellation : public TessellationContext {
  public:
    BucketTessellation(const Camera& camera, const PrimState& prim, int gridSize,
                       float rateScale = 1.0f)
        : camera_(camera),
          prim_(prim),
          gridSize_(gridSize),
          mpLength_(std::sqrt(std::max(prim.attrs->shadingRate * rateScale, 1e-4f))) {}
    Vec3 toRaster(const Vec3& p) const override {
        Vec3 c = transformPoint(prim_.open, p);
        if (c.z < camera_.eyePlane()) return Vec3(0, 0, c.z);
        return camera_.toRaster(c);
    }
    float hither() const override { return camera_.eyePlane(); }
    float micropolygonLength() const override { return mpLength_; }
    int gridSize() const override { return gridSize_; }
    const Attributes& attributes() const override { return *prim_.attrs; }
    const PrimitiveContext& primitive() const override { return *prim_.ctx; }
    void push(std::unique_ptr<Surface> s) override { splits.push_back(std::move(s)); }
    void push(std::unique_ptr<DicedGrid> g) override { grids.push_back(std::move(g)); }
    void push(std::vector<FramePrimitive> p) override {
        for (auto& f : p) expanded.push_back(std::move(f));
    }

    std::vector<std::unique_ptr<Surface>> splits;
    std::vector<std::unique_ptr<DicedGrid>> grids;
    std::vector<FramePrimitive> expanded;

  private:
    const Camera& camera_;
    const PrimState& prim_;
    int gridSize_;
    float mpLength_;
};

void FrameRenderer::processBucket(Bucket& b) {
    const RenderOptions& o = frame_.options;
    auto& buffer = sampleBuffers_.local();
    if (!buffer) {
        buffer = std::make_unique<SampleBuffer>(
            camera_, margin_, int(std::max(1.0f, std::round(o.pixelSamples[0]))),
            int(std::max(1.0f, std::round(o.pixelSamples[1]))), o.jitter, aovSize_,
            uint32_t(frame_.frameNumber) * 0x9e3779b9u);
        buffer->trackSecondDepth(depthFilter_ == SampleBuffer::DepthFilter::Midpoint);
        buffer->setCsg(&frame_.csg);
    }
    SampleBuffer& samples = *buffer;
    const bool hides = pass_.hides;
    if (hides) samples.start(b.x0, b.y0, b.x1, b.y1);
    HiderStats hs;
    int64_t tessTime = 0, shadeTime = 0, sampleTime = 0;
    // Front to back, so that what is hidden is found out before it costs anything; ties by key
    // keep the order the same whatever the scheduling.
    auto sampleHanded = [&] {
        auto ts = Clock::now();
        std::vector<std::shared_ptr<const ShadedGrid>> grids;
        {
            std::lock_guard lock(b.mutex);
            grids.swap(b.grids);
        }
        std::sort(grids.begin(), grids.end(), [](const auto& a, const auto& c) {
            return a->zmin != c->zmin ? a->zmin < c->zmin : a->key < c->key;
        });
        for (const auto& g : grids) samples.sample(*g, hs);
        sampleTime += (Clock::now() - ts).count();
    };
    // Grids that earlier buckets diced over this one.
    sampleHanded();
    // Then everything whose first bucket this is, nearest first; the queue only grows from here.
    std::vector<Item> queue;
    {
        std::lock_guard lock(b.mutex);
        queue.swap(b.queue);
    }
    auto farther = [](const Item& a, const Item& c) {
        return a.zmin != c.zmin ? a.zmin > c.zmin : a.key > c.key;
    };
    std::make_heap(queue.begin(), queue.end(), farther);
    while (!queue.empty()) {
        std::pop_heap(queue.begin(), queue.end(), farther);
        Item item = std::move(queue.back());
        queue.pop_back();
        // Wholly within this bucket's samples and behind what they already see: it cannot
        // show here, nor in the neighbours that share those pixels (they get the same
        // occluders), so it is never split, diced or shaded.
        if (!item.straddles && ((hides && samples.hidden(item.box, item.zmin)) ||
                                hiddenByEarlierPass(item.box, item.zmin))) {
            ++occluded_;
            continue;
        }
        auto tt = Clock::now();
        // The visibility pass wants depths, not shading: micropolygons of 2 x 2 pixels (a
        // quarter as many to dice and bound; the cube in a box's visibility passes took 30%
        // less time, its images the same to 0.00%). Not on displaced surfaces, whose
        // valleys narrower than that would be bridged, in front of the points the frame
        // shades there.
        const bool coarse = pass_.kind == PassKind::Visibility && !item.prim->displacement;
        BucketTessellation ctx(camera_, *item.prim, o.gridSize,
                               coarse ? kVisibilityRateScale : 1.0f);
        item.surface->tessellate(ctx);
        if (!ctx.splits.empty()) ++surfacesSplit_;
        uint64_t child = 0;
        for (const FramePrimitive& fp : ctx.expanded) {
            ++expanded_;
            addPrimitive(fp, mixKey(item.key, ++child), &b);
        }
        for (auto& s : ctx.splits) {
            Item c{std::move(s), item.prim, mixKey(item.key, ++child),
                   item.eyeSplits + (item.straddles ? 1 : 0)};
            place(std::move(c), &b);
        }
        tessTime += (Clock::now() - tt).count();
        for (auto& d : ctx.grids) {
            ++gridsDiced_;
            micropolygons_ += uint64_t(d->nu) * uint64_t(d->nv);
            auto ts = Clock::now();
            std::shared_ptr<const ShadedGrid> grid =
                shade(*d, *item.prim, mixKey(item.key, ++child), b);
            auto tsample = Clock::now();
            shadeTime += (tsample - ts).count();
            if (pass_.collectsTranslucent && !grid->opaque && !grid->bound.empty()) {
                std::lock_guard lock(translucentMutex_);
                translucentBounds_.push_back(grid->bound);
            }
            if (!hides) continue;
            int i0, j0, i1, j1;
            if (grid->bound.empty() || !bucketRange(grid->bound, i0, j0, i1, j1)) continue;
            for (int j = j0; j <= j1; ++j)
                for (int i = i0; i <= i1; ++i) {
                    Bucket& t = *buckets_[size_t(j) * size_t(nbx_) + size_t(i)];
                    if (&t == &b) continue;
                    // Beyond the declared bound, in a bucket left of or above this one: it may
                    // be finished or not, as the threads went, so the piece is lost there
                    // whichever (the image must not depend on the threads). Buckets right of
                    // and below this one wait for it (runBuckets): none has started.
                    if (t.i < b.i || t.j < b.j || t.done) {
                        ++lost_;
                        continue;
                    }
                    std::lock_guard lock(t.mutex);
                    t.grids.push_back(grid);
                }
            samples.sample(*grid, hs);
            sampleTime += (Clock::now() - tsample).count();
        }
        // Pieces that landed back in this bucket.
        std::lock_guard lock(b.mutex);
        if (!b.queue.empty()) {
            for (Item& it : b.queue) {
                queue.push_back(std::move(it));
                std::push_heap(queue.begin(), queue.end(), farther);
            }
            b.queue.clear();
        }
    }
    // Only earlier buckets hand grids over, and they are done; this is a safety net.
    if (hides) sampleHanded();
    tessNs_ += tessTime;
    shadeNs_ += shadeTime;
    sampleNs_ += sampleTime;
    auto t2 = Clock::now();
    if (pass_.leavesCullDepth) keepCullDepth(b, samples);
    if (pass_.resolvesImage) {  // the prepass only fills the irradiance cache
        std::vector<float> pixels;
        samples.resolve(filter_, depthFilter_, pixels);
        writeBucket(b, pixels);
    } else if (pass_.leavesVisibleDepth) {
        // The farthest depth of each pixel: nothing behind it can show there.
        std::vector<float> pixels;
        std::vector<uint8_t> back;
        if (samples.farthestDepths(pixels, &back)) {
            keepVisibleDepth(b, pixels, 1, &back);
        } else {
            samples.resolve(filter_, SampleBuffer::DepthFilter::Max, pixels);
            keepVisibleDepth(b, pixels, 5 + aovSize_);
        }
    }
    filterNs_ += (Clock::now() - t2).count();
    micropolygonVisits_ += hs.micropolygons;
    culledBlocks_ += hs.culledBlocks;
    sampleTests_ += hs.sampleTests;
    sampleHits_ += hs.sampleHits;
    b.done = true;
}

void FrameRenderer::runBuckets() {
    // Buckets in a wavefront from the top left: a bucket is ready when the ones above and to
    // its left are done, since only they can hand it geometry (and a row's first, when the
    // row kRowsAhead above is done). Of the ready ones the topmost
    // (then leftmost) goes first, so that the image's rows complete in order and go to the
    // files as they do: a task is a turn to take the best ready bucket, not a given bucket.
    int total = int(buckets_.size());
    if (buckets_.empty()) return;
    std::mutex readyMutex;
    std::vector<Bucket*> ready{buckets_[0].get()};
    auto later = [](const Bucket* a, const Bucket* c) {
        return a->j != c->j ? a->j > c->j : a->i > c->i;
    };
    parallel::withThreads(settings_.threads, [&] {
        parallel::feed(std::vector<int>{0}, [&](int, auto next) {
            Bucket* b;
            {
                std::lock_guard lock(readyMutex);
                std::pop_heap(ready.begin(), ready.end(), later);
                b = ready.back();
                ready.pop_back();
            }
            processBucket(*b);
            int done = ++bucketsDone_;
            if (settings_.progress && pass_.kind == PassKind::Final) {
                std::lock_guard lock(progressMutex_);
                settings_.progress(done, total);
            }
            auto release = [&](Bucket* n) {
                if (--n->waiting != 0) return;
                {
                    std::lock_guard lock(readyMutex);
                    ready.push_back(n);
                    std::push_heap(ready.begin(), ready.end(), later);
                }
                next(0);
            };
            if (b->i + 1 < nbx_)
                release(buckets_[size_t(b->j) * size_t(nbx_) + size_t(b->i + 1)].get());
            if (b->j + 1 < nby_)
                release(buckets_[size_t(b->j + 1) * size_t(nbx_) + size_t(b->i)].get());
            if (b->i + 1 == nbx_ && b->j + kRowsAhead < nby_)
                release(buckets_[size_t(b->j + kRowsAhead) * size_t(nbx_)].get());
        });
    });
}

}  // namespace reyes
