// Cache files: every record, so that later renders (other frames, the preview) start from a
// full cache. Little-endian binary: magic, version, record count, CRC-32 of the records, the
// writer's scene key (version 3 on; 0: none), then 68 words per record (41 floats before
// version 4, which added the temporal ratio and gradients; 63 before version 5, which added
// how the hemisphere was sampled: seed, samples and surface as integers, the rays' reach,
// and R_i as made).
// Damage anywhere is
// found before a record is used; a file written for another scene is refused.
#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "icache/cache.h"
#include "icache/record_io.h"
#include "util/file_replace.h"

namespace icache {

namespace {

constexpr char kMagic[8] = {'R', 'Y', 'I', 'C', 'A', 'C', 'H', 'E'};
constexpr uint32_t kVersion = 5;  // 4: without the sampling; 3: without the temporal fields;
                                  // 2: without the scene key
constexpr size_t kFloats = kRecordWords;
constexpr size_t kTemporalFloats = 63;
size_t floatsOf(uint32_t version) {
    return version >= 5 ? kFloats : version >= 4 ? kTemporalFloats : 41;
}

// The integer words: their bits, stored in the float slots.
float bitsToFloat(uint32_t u) {
    float f;
    std::memcpy(&f, &u, sizeof f);
    return f;
}
uint32_t floatToBits(float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
}

}  // namespace

void packRecord(const Record& r, float* f) {
    size_t k = 0;
    auto put = [&](const Vec3& v) {
        f[k++] = v.x;
        f[k++] = v.y;
        f[k++] = v.z;
    };
    put(r.P);
    put(r.N);
    put(r.E);
    for (int c = 0; c < 3; ++c) put(r.rotationGradient[c]);
    for (int c = 0; c < 3; ++c) put(r.translationGradient[c]);
    for (int c = 0; c < 3; ++c) put(r.dominant[c]);
    f[k++] = r.R.load(std::memory_order_relaxed);
    f[k++] = r.Roriginal.load(std::memory_order_relaxed);
    f[k++] = r.Rmin;
    f[k++] = r.Rmax;
    f[k++] = r.time;
    f[k++] = r.tau;
    put(r.temporalE);
    for (int c = 0; c < 3; ++c) put(r.temporalRotationGradient[c]);
    for (int c = 0; c < 3; ++c) put(r.temporalTranslationGradient[c]);
    f[k++] = bitsToFloat(r.seed);
    f[k++] = bitsToFloat(uint32_t(r.samples));
    f[k++] = bitsToFloat(r.surface);
    f[k++] = r.maxDistance;
    f[k++] = r.Rmade;
}

bool unpackRecord(const float* f, size_t floats, Record& r) {
    // (The integer words, 63-65, are bit patterns.)
    for (size_t k = 0; k < floats; ++k)
        if ((k < kTemporalFloats || k >= kTemporalFloats + 3) && !std::isfinite(f[k])) return false;
    size_t k = 0;
    auto get = [&](Vec3& v) {
        v = Vec3(f[k], f[k + 1], f[k + 2]);
        k += 3;
    };
    get(r.P);
    get(r.N);
    get(r.E);
    for (int c = 0; c < 3; ++c) get(r.rotationGradient[c]);
    for (int c = 0; c < 3; ++c) get(r.translationGradient[c]);
    for (int c = 0; c < 3; ++c) get(r.dominant[c]);
    r.R.store(f[k++], std::memory_order_relaxed);
    r.Roriginal.store(f[k++], std::memory_order_relaxed);
    r.Rmin = f[k++];
    r.Rmax = f[k++];
    r.time = f[k++];
    if (floats >= kTemporalFloats) {
        r.tau = f[k++];
        get(r.temporalE);
        for (int c = 0; c < 3; ++c) get(r.temporalRotationGradient[c]);
        for (int c = 0; c < 3; ++c) get(r.temporalTranslationGradient[c]);
    }
    if (floats >= kFloats) {
        r.seed = floatToBits(f[k++]);
        r.samples = int(floatToBits(f[k++]));
        r.surface = floatToBits(f[k++]);
        r.maxDistance = f[k++];
        r.Rmade = f[k++];
        if (r.samples < 0 || r.samples > (1 << 20) || !(r.maxDistance > 0)) return false;
    }
    if (floats < kFloats) r.Rmade = r.R.load();
    const float len = glm::length(r.N);
    if (!(len > 0) || !(r.R.load() > 0)) return false;
    r.N /= len;
    return true;
}

bool Cache::save(const std::string& path, std::string* error, uint64_t sceneKey) const {
    const uint64_t count = size();
    std::vector<float> all(static_cast<size_t>(count) * kFloats);
    for (uint64_t i = 0; i < count; ++i) packRecord(record(uint32_t(i)), &all[size_t(i) * kFloats]);
    const uint32_t crc = uint32_t(
        crc32(0L, reinterpret_cast<const Bytef*>(all.data()), uInt(all.size() * sizeof(float))));
    return reyes::replaceFile(
        path,
        [&](std::ostream& out) {
            out.write(kMagic, sizeof kMagic);
            out.write(reinterpret_cast<const char*>(&kVersion), sizeof kVersion);
            out.write(reinterpret_cast<const char*>(&count), sizeof count);
            out.write(reinterpret_cast<const char*>(&crc), sizeof crc);
            out.write(reinterpret_cast<const char*>(&sceneKey), sizeof sceneKey);
            out.write(reinterpret_cast<const char*>(all.data()),
                      std::streamsize(all.size() * sizeof(float)));
            return bool(out);
        },
        error);
}

bool Cache::load(const std::string& path, std::string* error, uint64_t sceneKey,
                 uint64_t* fileKeyOut) {
    std::ifstream in(path, std::ios::binary);
    auto fail = [&](const std::string& why) {
        if (error) *error = path + ": " + why;
        return false;
    };
    if (!in) return fail("cannot open the file");
    char magic[8];
    uint32_t version = 0;
    uint64_t count = 0;
    if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0)
        return fail("not an irradiance cache file (bad magic)");
    if (!in.read(reinterpret_cast<char*>(&version), sizeof version) || version < 2 ||
        version > kVersion)
        return fail("unsupported cache file version " + std::to_string(version));
    uint32_t crc = 0;
    uint64_t fileKey = 0;
    if (!in.read(reinterpret_cast<char*>(&count), sizeof count) ||
        !in.read(reinterpret_cast<char*>(&crc), sizeof crc) ||
        (version >= 3 && !in.read(reinterpret_cast<char*>(&fileKey), sizeof fileKey)))
        return fail("truncated header");
    // Records of another scene would sit on surfaces that are not there, or give their light
    // to surfaces that happen to lie where theirs did.
    if (sceneKey != 0 && fileKey != 0 && fileKey != sceneKey)
        return fail("written for a different scene (its world holds other geometry, lights or shaders)");
    // The file must hold what its header says, before anything is allocated for it.
    const size_t floats = floatsOf(version);
    const auto start = in.tellg();
    in.seekg(0, std::ios::end);
    const auto bytes = uint64_t(in.tellg() - start);
    in.seekg(start);
    if (count > bytes / (floats * sizeof(float)) || bytes != count * floats * sizeof(float))
        return fail("the header says " + std::to_string(count) + " records, the file holds " +
                    std::to_string(bytes / (floats * sizeof(float))));
    std::vector<float> all(static_cast<size_t>(count) * floats);
    if (!in.read(reinterpret_cast<char*>(all.data()), std::streamsize(all.size() * sizeof(float))))
        return fail("truncated");
    if (uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(all.data()), uInt(all.size() * sizeof(float)))) != crc)
        return fail("the records do not match their checksum (the file is damaged)");
    std::vector<Record> records(static_cast<size_t>(count));
    for (uint64_t i = 0; i < count; ++i)
        if (!unpackRecord(&all[size_t(i) * floats], floats, records[size_t(i)]))
            return fail("record " + std::to_string(i) + " is not valid");
    // Only a whole, valid file adds anything.
    if (fileKeyOut) *fileKeyOut = fileKey;
    std::lock_guard lock(writer_);
    for (const Record& r : records) store(r);
    return true;
}

}  // namespace icache
