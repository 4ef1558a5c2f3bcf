#include "icache/photon_map.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>

#include "util/file_replace.h"

namespace icache {

namespace {

constexpr char kMagic[8] = {'R', 'Y', 'P', 'H', 'O', 'T', 'O', 'N'};
constexpr uint32_t kVersion = 1;
constexpr size_t kWords = 13;  // P, power, dir, N, then bounces as integer bits

void pack(const Photon& p, uint32_t* w) {
    const float f[12] = {p.P.x,   p.P.y,   p.P.z,   p.power.x, p.power.y, p.power.z,
                         p.dir.x, p.dir.y, p.dir.z, p.N.x,     p.N.y,     p.N.z};
    std::memcpy(w, f, sizeof f);
    w[12] = p.bounces;
}

Photon unpack(const uint32_t* w) {
    float f[12];
    std::memcpy(f, w, sizeof f);
    Photon p;
    p.P = Vec3(f[0], f[1], f[2]);
    p.power = Vec3(f[3], f[4], f[5]);
    p.dir = Vec3(f[6], f[7], f[8]);
    p.N = Vec3(f[9], f[10], f[11]);
    p.bounces = w[12];
    return p;
}

// The k nearest so far: a max-heap on squared distance.
struct Gather {
    Vec3 p;
    size_t k;
    float r2;
    std::vector<std::pair<float, uint32_t>> heap;
    void offer(float d2, uint32_t i) {
        if (d2 >= r2) return;
        if (heap.size() < k) {
            heap.emplace_back(d2, i);
            std::push_heap(heap.begin(), heap.end());
            if (heap.size() == k) r2 = heap.front().first;
            return;
        }
        std::pop_heap(heap.begin(), heap.end());
        heap.back() = {d2, i};
        std::push_heap(heap.begin(), heap.end());
        r2 = heap.front().first;
    }
};

}  // namespace

void PhotonMap::build() {
    photons_.shrink_to_fit();
    splits_.assign(photons_.size(), 0);
    buildRange(0, photons_.size());
}

// The node of [lo, hi) is its median, split on the range's widest axis; the halves on either
// side are its subtrees. No pointers: the tree is the order of the array.
void PhotonMap::buildRange(size_t lo, size_t hi) {
    while (hi - lo > 1) {
        Vec3 a(1e30f), b(-1e30f);
        for (size_t i = lo; i < hi; ++i) {
            a = glm::min(a, photons_[i].P);
            b = glm::max(b, photons_[i].P);
        }
        const Vec3 extent = b - a;
        const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0
                         : extent.y >= extent.z                       ? 1
                                                                      : 2;
        const size_t mid = lo + (hi - lo) / 2;
        std::nth_element(
            photons_.begin() + long(lo), photons_.begin() + long(mid), photons_.begin() + long(hi),
            [axis](const Photon& x, const Photon& y) { return x.P[axis] < y.P[axis]; });
        splits_[mid] = uint8_t(axis);
        buildRange(lo, mid);
        lo = mid + 1;
    }
}

void PhotonMap::nearest(const Vec3& p, int count, float maxDistance,
                        std::vector<uint32_t>& out) const {
    out.clear();
    if (photons_.empty() || count <= 0) return;
    Gather g{p, size_t(count), maxDistance * maxDistance, {}};
    g.heap.reserve(size_t(count));
    // Depth-first, the near side first; the far side only where the split plane is nearer
    // than the farthest photon kept.
    struct Range {
        size_t lo, hi;
        float plane2;  // squared distance to the split plane that cut it off
    };
    Range stack[128];
    int top = 0;
    stack[top++] = {0, photons_.size(), 0.0f};
    while (top > 0) {
        Range r = stack[--top];
        if (r.plane2 >= g.r2) continue;  // the radius shrank past it since
        while (r.hi > r.lo) {
            const size_t mid = r.lo + (r.hi - r.lo) / 2;
            const Photon& ph = photons_[mid];
            const Vec3 d = p - ph.P;
            g.offer(glm::dot(d, d), uint32_t(mid));
            if (r.hi - r.lo == 1) break;
            const int axis = splits_[mid];
            const float off = d[axis];
            const float plane2 = off * off;
            const Range nearSide = off < 0 ? Range{r.lo, mid, 0.0f} : Range{mid + 1, r.hi, 0.0f};
            const Range farSide = off < 0 ? Range{mid + 1, r.hi, plane2} : Range{r.lo, mid, plane2};
            if (plane2 < g.r2 && farSide.hi > farSide.lo && top < 128) stack[top++] = farSide;
            r = nearSide;
        }
    }
    std::sort_heap(g.heap.begin(), g.heap.end());
    out.reserve(g.heap.size());
    for (const auto& [d2, i] : g.heap) out.push_back(i);
}

Estimate PhotonMap::estimate(const Vec3& p, const Vec3& n, const EstimateRequest& req) const {
    Estimate e;
    std::vector<uint32_t> near;
    nearest(p, req.count, req.maxDistance, near);
    if (near.empty()) return e;
    const Vec3 far = photons_[near.back()].P - p;
    const float r2 = glm::dot(far, far);
    if (!(r2 > 0)) return e;
    const float r = std::sqrt(r2);
    float norm = 1;
    if (req.filter == PhotonFilter::Cone) norm = 1.0f / 3.0f;
    if (req.filter == PhotonFilter::Epanechnikov) norm = 0.5f;
    // The farthest photon only says how far the others reach: of N_p photons with a uniform
    // density, N_p - 1 lie strictly inside r on average, so counting it too would make the
    // box estimate N_p / (N_p - 1) too bright (the cone and Epanechnikov filters give it no
    // weight anyway).
    const size_t counted = near.size() > 1 ? near.size() - 1 : near.size();
    for (size_t k = 0; k < counted; ++k) {
        const Photon& ph = photons_[near[k]];
        if (ph.bounces < req.minBounces || ph.bounces > req.maxBounces) continue;
        // From the front, stored on a surface facing the same way (not through a thin wall).
        if (glm::dot(ph.dir, n) >= 0 || glm::dot(ph.N, n) < 0.5f) continue;
        float w = 1;
        const Vec3 d = ph.P - p;
        if (req.filter == PhotonFilter::Cone) w = 1.0f - std::sqrt(glm::dot(d, d)) / r;
        if (req.filter == PhotonFilter::Epanechnikov) w = 1.0f - glm::dot(d, d) / r2;
        e.E += ph.power * std::max(0.0f, w);
        if (ph.bounces > 0) e.indirect += ph.power * std::max(0.0f, w);
        ++e.photons;
    }
    e.E /= 3.14159265f * r2 * norm;
    e.indirect /= 3.14159265f * r2 * norm;
    e.radius = r;
    return e;
}

Vec3 PhotonMap::lower() const {
    Vec3 a(photons_.empty() ? 0.0f : 1e30f);
    for (const Photon& p : photons_) a = glm::min(a, p.P);
    return a;
}
Vec3 PhotonMap::upper() const {
    Vec3 b(photons_.empty() ? 0.0f : -1e30f);
    for (const Photon& p : photons_) b = glm::max(b, p.P);
    return b;
}
Vec3 PhotonMap::totalPower() const {
    Vec3 s(0.0f);
    for (const Photon& p : photons_) s += p.power;
    return s;
}

bool PhotonMap::save(const std::string& path, std::string* error) const {
    const uint64_t count = photons_.size();
    std::vector<uint32_t> body(size_t(count) * kWords);
    for (size_t i = 0; i < photons_.size(); ++i) pack(photons_[i], &body[i * kWords]);
    const uint32_t crc = uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(body.data()),
                                        uInt(body.size() * sizeof(uint32_t))));
    return reyes::replaceFile(
        path,
        [&](std::ostream& out) {
            out.write(kMagic, sizeof kMagic);
            out.write(reinterpret_cast<const char*>(&kVersion), sizeof kVersion);
            out.write(reinterpret_cast<const char*>(&count), sizeof count);
            out.write(reinterpret_cast<const char*>(&emitted), sizeof emitted);
            out.write(reinterpret_cast<const char*>(&crc), sizeof crc);
            out.write(reinterpret_cast<const char*>(body.data()),
                      std::streamsize(body.size() * sizeof(uint32_t)));
            return bool(out);
        },
        error);
}

bool PhotonMap::load(const std::string& path, std::string* error) {
    std::ifstream in(path, std::ios::binary);
    auto fail = [&](const std::string& why) {
        if (error) *error = path + ": " + why;
        return false;
    };
    if (!in) return fail("cannot open the file");
    char magic[8];
    uint32_t version = 0, crc = 0;
    uint64_t count = 0, emittedInFile = 0;
    if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0)
        return fail("not a photon map (bad magic)");
    if (!in.read(reinterpret_cast<char*>(&version), sizeof version) || version != kVersion)
        return fail("unsupported photon map version " + std::to_string(version));
    if (!in.read(reinterpret_cast<char*>(&count), sizeof count) ||
        !in.read(reinterpret_cast<char*>(&emittedInFile), sizeof emittedInFile) ||
        !in.read(reinterpret_cast<char*>(&crc), sizeof crc))
        return fail("truncated header");
    // The count must fit what is there before anything is allocated for it.
    const std::streamoff start = in.tellg();
    in.seekg(0, std::ios::end);
    const std::streamoff bytes = in.tellg() - start;
    in.seekg(start);
    if (count > uint64_t(bytes) / (kWords * sizeof(uint32_t)) ||
        uint64_t(bytes) != count * kWords * sizeof(uint32_t))
        return fail("the file is " + std::to_string(bytes) + " bytes past its header, not the " +
                    std::to_string(count * kWords * sizeof(uint32_t)) + " its " +
                    std::to_string(count) + " photons need");
    std::vector<uint32_t> body(size_t(count) * kWords);
    if (!in.read(reinterpret_cast<char*>(body.data()),
                 std::streamsize(body.size() * sizeof(uint32_t))))
        return fail("truncated photons");
    const uint32_t actual = uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(body.data()),
                                           uInt(body.size() * sizeof(uint32_t))));
    if (actual != crc) return fail("damaged (checksum mismatch)");
    std::vector<Photon> photons;
    photons.resize(size_t(count));
    for (size_t i = 0; i < photons.size(); ++i) {
        photons[i] = unpack(&body[i * kWords]);
        const Photon& p = photons[i];
        if (!std::isfinite(p.P.x + p.P.y + p.P.z + p.power.x + p.power.y + p.power.z))
            return fail("photon " + std::to_string(i) + " is not finite");
    }
    photons_ = std::move(photons);
    emitted = emittedInFile;
    build();
    return true;
}

uint64_t EstimateCache::key(int x, int y, int z) const {
    return (uint64_t(uint32_t(x) & 0x1fffffu) << 42) | (uint64_t(uint32_t(y) & 0x1fffffu) << 21) |
           uint64_t(uint32_t(z) & 0x1fffffu);
}

bool EstimateCache::lookup(const Vec3& p, const Vec3& n,
                           const std::function<bool(uint32_t)>& visible, Estimate& out) const {
    const uint64_t k = key(int(std::floor(p.x / cell_)), int(std::floor(p.y / cell_)),
                           int(std::floor(p.z / cell_)));
    Shard& shard = shardOf(k);
    std::shared_lock lock(shard.mutex);
    auto it = shard.cells.find(k);
    if (it == shard.cells.end()) return false;
    // The entries that answer, summed in an order of their own (a cell's order is the threads'
    // order of insertion, and float sums depend on it).
    struct Answer {
        float w;
        const Entry* e;
    };
    Answer answers[16];
    int count = 0;
    for (const Entry& e : it->second) {
        const float cosine = glm::dot(n, e.N);
        if (cosine < 0.9f) continue;
        const Vec3 d = p - e.P;
        const float reach = accuracy_ * e.radius;
        if (glm::dot(d, d) >= reach * reach) continue;
        const float w = 1.0f / (std::sqrt(glm::dot(d, d)) / e.radius +
                                std::sqrt(std::max(0.0f, 1.0f - cosine)) + 1e-6f);
        if (w <= 1.0f / accuracy_) continue;
        if (visible && !visible(e.owner)) continue;
        if (count < 16) {
            answers[count++] = {w, &e};
        } else {
            // Full: the weakest goes (ties by position, so that the choice is the order's own).
            int weakest = 0;
            for (int a = 1; a < 16; ++a)
                if (answers[a].w < answers[weakest].w) weakest = a;
            if (w > answers[weakest].w) answers[weakest] = {w, &e};
        }
    }
    if (count == 0) return false;
    std::sort(answers, answers + count, [](const Answer& a, const Answer& b) {
        if (a.w != b.w) return a.w > b.w;
        if (a.e->P.x != b.e->P.x) return a.e->P.x < b.e->P.x;
        if (a.e->P.y != b.e->P.y) return a.e->P.y < b.e->P.y;
        return a.e->P.z < b.e->P.z;
    });
    float weightSum = 0;
    Estimate sum;
    for (int a = 0; a < count; ++a) {
        const float w = answers[a].w;
        weightSum += w;
        sum.E += w * answers[a].e->E;
        sum.indirect += w * answers[a].e->indirect;
        sum.radius += w * answers[a].e->radius;
    }
    out.E = sum.E / weightSum;
    out.indirect = sum.indirect / weightSum;
    out.radius = sum.radius / weightSum;
    out.photons = 0;
    return true;
}

void EstimateCache::insert(const Entry& e) {
    ++entries_;
    // Every cell its reach (a R_i) touches.
    // (At most 4 cells each way: past that it answers no farther.)
    const float reach = std::min(accuracy_ * e.radius, 4 * cell_);
    const Vec3 lo = (e.P - Vec3(reach)) / cell_, hi = (e.P + Vec3(reach)) / cell_;
    for (int x = int(std::floor(lo.x)); x <= int(std::floor(hi.x)); ++x)
        for (int y = int(std::floor(lo.y)); y <= int(std::floor(hi.y)); ++y)
            for (int z = int(std::floor(lo.z)); z <= int(std::floor(hi.z)); ++z) {
                const uint64_t k = key(x, y, z);
                Shard& shard = shardOf(k);
                std::unique_lock lock(shard.mutex);
                shard.cells[k].push_back(e);
            }
}

size_t EstimateCache::size() const {
    return entries_.load();
}

float typicalRadius(const PhotonMap& map, int count) {
    if (map.empty()) return 1.0f;
    std::vector<float> radii;
    const size_t step = std::max<size_t>(1, map.size() / 64);
    for (size_t i = 0; i < map.size(); i += step) {
        const Photon& ph = map.photon(i);
        EstimateRequest req;
        req.count = count;
        const Estimate e = map.estimate(ph.P, ph.N, req);
        if (e.radius > 0) radii.push_back(e.radius);
    }
    if (radii.empty()) return 1.0f;
    std::nth_element(radii.begin(), radii.begin() + long(radii.size() / 2), radii.end());
    return radii[radii.size() / 2];
}

}  // namespace icache
