#include "reyes/shot_cache.h"

#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "icache/record_io.h"
#include "util/file_replace.h"

namespace reyes {

const ShotCache::Frame* ShotCache::frame(int frame) const {
    auto it = frames_.find(frame);
    return it == frames_.end() ? nullptr : &it->second;
}

bool ShotCache::previous(int frame, int& out) const {
    auto it = frames_.lower_bound(frame);
    if (it == frames_.begin()) return false;
    out = std::prev(it)->first;
    return true;
}

void ShotCache::beginFrame(int frame, uint64_t worldKey, std::map<uint32_t, Mat4> surfaces) {
    Frame& f = frames_[frame];
    f.worldKey = worldKey;
    f.surfaces = std::move(surfaces);
    f.counts = ShotFrameCounts{};
}

bool ShotCache::motion(const icache::Record& r, int t, Mat4& out) const {
    out = Mat4(1.0f);
    if (r.surface == icache::Record::kNoSurface) return true;
    const Frame* birth = frame(int(r.time));
    const Frame* now = frame(t);
    if (!birth || !now) return false;
    auto b = birth->surfaces.find(r.surface), n = now->surfaces.find(r.surface);
    if (b == birth->surfaces.end() || n == now->surfaces.end()) return false;
    if (b->second != n->second) out = n->second * glm::inverse(b->second);
    return true;
}

bool ShotCache::surfaceMoved(uint32_t tag, int from, int to) const {
    const Frame *a = frame(from), *b = frame(to);
    if (!a || !b) return true;
    auto i = a->surfaces.find(tag), j = b->surfaces.find(tag);
    return i == a->surfaces.end() || j == b->surfaces.end() || i->second != j->second;
}

glm::mat3 ShotCache::rotationOf(const Mat4& motion) {
    // Normals and gradients (covectors) turn by the inverse transpose; a rigid motion's is
    // its rotation, and uniform scale is taken out so that their lengths stay.
    glm::mat3 m = glm::transpose(glm::inverse(glm::mat3(motion)));
    const float scale = std::cbrt(std::fabs(glm::determinant(m)));
    return scale > 0 ? m / scale : glm::mat3(1.0f);
}

icache::Record ShotCache::carried(const icache::Record& r, const Mat4& motion) {
    icache::Record out = r;
    if (motion == Mat4(1.0f)) return out;
    const glm::mat3 turn = rotationOf(motion);
    out.P = Vec3(motion * glm::vec4(r.P, 1.0f));
    out.N = glm::normalize(turn * r.N);
    for (int c = 0; c < 3; ++c) {
        out.rotationGradient[c] = turn * r.rotationGradient[c];
        out.translationGradient[c] = turn * r.translationGradient[c];
        out.dominant[c] = turn * r.dominant[c];
        out.temporalRotationGradient[c] = turn * r.temporalRotationGradient[c];
        out.temporalTranslationGradient[c] = turn * r.temporalTranslationGradient[c];
    }
    return out;
}

void ShotCache::endAt(size_t index, int t) {
    icache::Record& r = records_[index];
    const float age = float(t) - r.time;
    if (!(age >= 1) || !icache::temporallyValid(r, float(t), settings)) return;
    // Valid while |tau - 1| age' <= a^t (eq. 6.4): up to age - 1, not at age.
    // (Valid at t, its |tau - 1| is below a^t / age: this only shortens its life.)
    r.tau = 1.0f + settings.accuracy / (age - 0.5f);
}

size_t ShotCache::fill(icache::Cache& cache, int t, uint32_t owner) const {
    size_t n = 0;
    for (const icache::Record& r : records_) {
        if (!icache::temporallyValid(r, float(t), settings)) continue;
        Mat4 m;
        if (!motion(r, t, m)) continue;
        icache::Record c = carried(r, m);
        c.owner = owner;
        cache.add(c);  // clamped when it was made
        ++n;
    }
    return n;
}

void ShotCache::endFrame(int t, const icache::Cache& cache, float smoothing) {
    Frame& f = frames_[t];
    int before = 0;
    const bool hasBefore = previous(t, before);
    const auto bornHere = [t](const icache::Record& r) { return r.time == float(t); };
    for (icache::Record& r : records_) {
        if (icache::temporallyValid(r, float(t), settings)) {
            ++f.counts.reused;
            continue;
        }
        if (!hasBefore || !icache::temporallyValid(r, float(before), settings)) continue;
        ++f.counts.expired;
        // Its replacement: the strongest record made here at its place (eq. 6.7), in the
        // record's own (birth) frame for the gradients.
        Mat4 m;
        const bool here = motion(r, t, m);
        const icache::Record at = here ? carried(r, m) : r;
        const int64_t id = here ? cache.strongest(at.P, at.N, bornHere) : -1;
        if (id < 0) {
            ++f.counts.deleted;  // §6.5: nothing needed it here
            // Its neighbours take its place: towards what they give there at t, so that it
            // fades into them instead of leaving a step where it was (its own gradients kept).
            icache::Interpolated q;
            if (here && settings.gradients == icache::TemporalGradients::Interpolated &&
                cache.query(at.P, at.N, q, smoothing)) {
                icache::Record towards = r;
                towards.E = q.E;
                towards.time = float(t);
                icache::setInterpolatedGradients(r, towards);
            }
            continue;
        }
        ++f.counts.replaced;
        if (settings.gradients == icache::TemporalGradients::Interpolated)
            icache::setInterpolatedGradients(r,
                                             carried(cache.record(uint32_t(id)), glm::inverse(m)));
    }
    for (uint32_t id = 0; id < uint32_t(cache.size()); ++id) {
        const icache::Record& r = cache.record(id);
        if (!bornHere(r)) continue;
        records_.push_back(r);
        records_.back().owner = 0;
        ++f.counts.made;
    }
}

namespace {

constexpr char kMagic[8] = {'R', 'Y', 'S', 'H', 'O', 'T', '\0', '\0'};
constexpr uint32_t kVersion = 1;

template <typename T>
void put(std::string& out, const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// Reads from a byte range, refusing to go past its end.
struct Reader {
    const char* p;
    const char* end;
    template <typename T>
    bool get(T& v) {
        if (size_t(end - p) < sizeof v) return false;
        std::memcpy(&v, p, sizeof v);
        p += sizeof v;
        return true;
    }
};

}  // namespace

bool ShotCache::save(const std::string& path, std::string* error) const {
    std::string body;
    put(body, settings.accuracy);
    put(body, int32_t(settings.maxLifespan));
    put(body, int32_t(settings.gradients));
    put(body, uint32_t(frames_.size()));
    for (const auto& [number, f] : frames_) {
        put(body, int32_t(number));
        put(body, f.worldKey);
        for (int64_t c : {f.counts.made, f.counts.reused, f.counts.expired, f.counts.replaced,
                          f.counts.deleted})
            put(body, c);
        put(body, uint32_t(f.surfaces.size()));
        for (const auto& [tag, m] : f.surfaces) {
            put(body, tag);
            body.append(reinterpret_cast<const char*>(&m[0][0]), 16 * sizeof(float));
        }
    }
    put(body, uint64_t(records_.size()));
    put(body, uint32_t(icache::kRecordWords));
    std::vector<float> words(icache::kRecordWords);
    for (const icache::Record& r : records_) {
        icache::packRecord(r, words.data());
        body.append(reinterpret_cast<const char*>(words.data()), words.size() * sizeof(float));
    }
    const uint32_t crc =
        uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size())));
    return replaceFile(
        path,
        [&](std::ostream& out) {
            const uint64_t bytes = body.size();
            out.write(kMagic, sizeof kMagic);
            out.write(reinterpret_cast<const char*>(&kVersion), sizeof kVersion);
            out.write(reinterpret_cast<const char*>(&crc), sizeof crc);
            out.write(reinterpret_cast<const char*>(&bytes), sizeof bytes);
            out.write(body.data(), std::streamsize(body.size()));
            return bool(out);
        },
        error);
}

bool ShotCache::load(const std::string& path, std::string* error) {
    auto fail = [&](const std::string& why) {
        if (error) *error = path + ": " + why;
        return false;
    };
    std::ifstream in(path, std::ios::binary);
    if (!in) return fail("cannot open the file");
    char magic[8];
    uint32_t version = 0, crc = 0;
    uint64_t bytes = 0;
    if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0)
        return fail("not a shot cache file (bad magic)");
    if (!in.read(reinterpret_cast<char*>(&version), sizeof version) || version != kVersion)
        return fail("unsupported shot cache file version " + std::to_string(version));
    if (!in.read(reinterpret_cast<char*>(&crc), sizeof crc) ||
        !in.read(reinterpret_cast<char*>(&bytes), sizeof bytes))
        return fail("truncated header");
    const auto start = in.tellg();
    in.seekg(0, std::ios::end);
    const uint64_t held = uint64_t(in.tellg() - start);
    in.seekg(start);
    if (held != bytes)
        return fail("the header says " + std::to_string(bytes) + " bytes, the file holds " +
                    std::to_string(held));
    std::string body(size_t(bytes), '\0');
    if (!in.read(body.data(), std::streamsize(bytes))) return fail("truncated");
    if (uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))) != crc)
        return fail("the file does not match its checksum (it is damaged)");
    Reader rd{body.data(), body.data() + body.size()};
    ShotCache shot;
    int32_t lifespan = 0, gradients = 0;
    uint32_t frameCount = 0;
    if (!rd.get(shot.settings.accuracy) || !rd.get(lifespan) || !rd.get(gradients) ||
        !rd.get(frameCount) || gradients < 0 || gradients > 2)
        return fail("bad settings");
    shot.settings.maxLifespan = lifespan;
    shot.settings.gradients = icache::TemporalGradients(gradients);
    for (uint32_t i = 0; i < frameCount; ++i) {
        int32_t number = 0;
        uint32_t surfaces = 0;
        Frame f;
        if (!rd.get(number) || !rd.get(f.worldKey) || !rd.get(f.counts.made) ||
            !rd.get(f.counts.reused) || !rd.get(f.counts.expired) || !rd.get(f.counts.replaced) ||
            !rd.get(f.counts.deleted) || !rd.get(surfaces) ||
            uint64_t(surfaces) * (4 + 64) > uint64_t(rd.end - rd.p))
            return fail("frame " + std::to_string(i) + " is truncated");
        for (uint32_t s = 0; s < surfaces; ++s) {
            uint32_t tag = 0;
            Mat4 m;
            rd.get(tag);
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r) rd.get(m[c][r]);
            f.surfaces[tag] = m;
        }
        shot.frames_[number] = std::move(f);
    }
    uint64_t count = 0;
    uint32_t words = 0;
    if (!rd.get(count) || !rd.get(words) || words != icache::kRecordWords)
        return fail("the records' size does not match the file");
    const uint64_t left = uint64_t(rd.end - rd.p);  // (a count that overflows is refused too)
    if (count > left / (words * sizeof(float)) || count * words * sizeof(float) != left)
        return fail("the records' size does not match the file");
    shot.records_.resize(size_t(count));
    std::vector<float> w(words);
    for (uint64_t i = 0; i < count; ++i) {
        for (float& x : w) rd.get(x);
        if (!icache::unpackRecord(w.data(), words, shot.records_[size_t(i)]))
            return fail("record " + std::to_string(i) + " is not valid");
    }
    *this = std::move(shot);
    return true;
}

}  // namespace reyes
