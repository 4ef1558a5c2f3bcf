#include "icache/cache_merge.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "icache/cache.h"
#include "icache/record_io.h"

namespace icache {

bool mergeCacheFiles(const std::vector<std::string>& inputs, const std::string& output,
                     float tolerance, MergeResult& result, std::string& error) {
    result = MergeResult{};
    if (inputs.empty()) {
        error = "no cache files to merge";
        return false;
    }
    // Every input's records, as their file words (a total order independent of the inputs').
    std::vector<std::vector<uint32_t>> words;
    uint64_t key = 0;
    for (size_t k = 0; k < inputs.size(); ++k) {
        Cache one;
        uint64_t fileKey = 0;
        if (!one.load(inputs[k], &error, 0, &fileKey)) return false;
        if (k > 0 && fileKey != key) {
            error = inputs[k] + " was made for another world than " + inputs[0] +
                    " (scene keys differ)";
            return false;
        }
        key = fileKey;
        for (uint32_t i = 0; i < one.size(); ++i) {
            std::vector<float> f(kRecordWords);
            packRecord(one.record(i), f.data());
            std::vector<uint32_t> w(kRecordWords);
            std::memcpy(w.data(), f.data(), kRecordWords * sizeof(float));
            words.push_back(std::move(w));
        }
    }
    result.read = words.size();
    std::sort(words.begin(), words.end());
    words.erase(std::unique(words.begin(), words.end()), words.end());
    std::vector<Record> records(words.size());
    for (size_t i = 0; i < words.size(); ++i) {
        std::vector<float> f(kRecordWords);
        std::memcpy(f.data(), words[i].data(), kRecordWords * sizeof(float));
        unpackRecord(f.data(), kRecordWords, records[i]);
    }
    // Near duplicates: a hash grid of the kept records, cells the size of the largest reach.
    float reach = 0;
    for (const Record& r : records) reach = std::max(reach, tolerance * r.R.load());
    const float cell = reach > 0 ? reach : 1.0f;
    auto cellOf = [&](const Vec3& p) {
        return std::array<int64_t, 3>{int64_t(std::floor(p.x / cell)),
                                      int64_t(std::floor(p.y / cell)),
                                      int64_t(std::floor(p.z / cell))};
    };
    struct CellHash {
        size_t operator()(const std::array<int64_t, 3>& c) const {
            return size_t(c[0] * 73856093) ^ size_t(c[1] * 19349663) ^ size_t(c[2] * 83492791);
        }
    };
    std::unordered_map<std::array<int64_t, 3>, std::vector<uint32_t>, CellHash> grid;
    Cache merged;
    const float cosLimit = std::cos(3.14159265f / 180.0f);
    for (const Record& r : records) {
        bool duplicate = false;
        if (reach > 0) {
            const auto c = cellOf(r.P);
            for (int64_t dx = -1; dx <= 1 && !duplicate; ++dx)
                for (int64_t dy = -1; dy <= 1 && !duplicate; ++dy)
                    for (int64_t dz = -1; dz <= 1 && !duplicate; ++dz) {
                        auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
                        if (it == grid.end()) continue;
                        for (uint32_t k : it->second) {
                            const Record& kept = merged.record(k);
                            const float limit = tolerance * std::min(kept.R.load(), r.R.load());
                            if (glm::length(kept.P - r.P) <= limit &&
                                glm::dot(kept.N, r.N) >= cosLimit) {
                                duplicate = true;
                                break;
                            }
                        }
                    }
        }
        if (duplicate) {
            ++result.duplicates;
            continue;
        }
        const uint32_t index = merged.add(r);
        grid[cellOf(r.P)].push_back(index);
    }
    result.duplicates += result.read - records.size();  // the exact copies
    result.written = merged.size();
    return merged.save(output, &error, key);
}

}  // namespace icache
