#include "icache/hemisphere.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "icache/scratch.h"
#include "util/constants.h"
#include "util/hash.h"

namespace icache {

using reyes::kPi;

namespace {

// A small counter-based generator: the jitter of cell c of a record depends only on the seed.
inline uint32_t hash(uint32_t h) {
    return reyes::hash32(h);
}
inline float unit(uint32_t bits) {
    return reyes::unitFloat(bits);
}

// The mean of tan(theta) over row j, whose sin^2(theta) is uniform in [j/M, (j+1)/M] under
// cosine-weighted sampling: the integral of sqrt(x / (1 - x)) is asin(sqrt x) - sqrt(x (1-x)).
// (Eq. 2.4 takes tan at the cell centre; that underweights the row at the horizon, whose mean
// tangent is 2 sqrt(M) against sqrt(2 M) at the centre, and biases the gradient low by some 7%
// at M = 36. The mean is the exact weight of a cell for radiance constant over it.)
inline float meanTangent(int j, int M) {
    auto F = [](double x) { return std::asin(std::sqrt(x)) - std::sqrt(x * (1 - x)); };
    const double a = double(j) / M, b = double(j + 1) / M;
    return float((F(b) - F(a)) / (b - a));
}

// Elevation of the boundary before row j: theta_{j-} = acos sqrt(1 - j / M).
inline float cosBoundary(int j, int M) { return std::sqrt(std::max(0.0f, 1.0f - float(j) / float(M))); }

// The jitter of cell c's first ray (hemisphereDirections'), and the direction of the point
// (z1, z2) of the cell (eq. 2.3).
void cellJitter(uint32_t seed, uint32_t cell, float& z1, float& z2) {
    const uint32_t h = hash(seed ^ hash(cell * 2654435761u + 0x9e3779b9u));
    z1 = unit(h);
    z2 = unit(hash(h ^ 0x68bc21ebu));
}

Vec3 cellDirection(const Frame& frame, const Stratification& s, int j, int k, float z1, float z2) {
    const float sin2 = (float(j) + z1) / float(s.M);
    const float sinT = std::sqrt(sin2), cosT = std::sqrt(std::max(0.0f, 1.0f - sin2));
    const float phi = 2.0f * kPi * (float(k) + z2) / float(s.N);
    return frame.toWorld(Vec3(sinT * std::cos(phi), sinT * std::sin(phi), cosT));
}

float luminance(const Color& c) {
    return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
}

}  // namespace

Stratification Stratification::forSamples(int samples) {
    // M N = samples with N = pi M.
    Stratification s;
    s.M = std::max(1, int(std::lround(std::sqrt(float(std::max(samples, 1)) / kPi))));
    s.N = std::max(3, int(std::lround(float(std::max(samples, 1)) / float(s.M))));
    return s;
}

Frame Frame::around(const Vec3& normal) {
    Frame f;
    f.n = glm::normalize(normal);
    // Duff et al. 2017: continuous except at n.z = -1 exactly, branch-free otherwise.
    float sign = std::copysign(1.0f, f.n.z);
    float a = -1.0f / (sign + f.n.z);
    float c = f.n.x * f.n.y * a;
    f.t = Vec3(1.0f + sign * f.n.x * f.n.x * a, sign * c, -sign * f.n.x);
    f.b = Vec3(c, sign + f.n.y * f.n.y * a, -f.n.y);
    return f;
}

void hemisphereDirections(const Frame& frame, const Stratification& s, uint32_t seed,
                          std::vector<Vec3>& directions) {
    directions.resize(size_t(s.count()));
    for (int j = 0; j < s.M; ++j)
        for (int k = 0; k < s.N; ++k) {
            const uint32_t cell = uint32_t(j * s.N + k);
            float z1, z2;
            cellJitter(seed, cell, z1, z2);
            // eq. 2.3: theta = acos sqrt(1 - (j + z1) / M), phi = 2 pi (k + z2) / N
            directions[cell] = cellDirection(frame, s, j, k, z1, z2);
        }
}

void superSampleCells(const Frame& frame, const Stratification& s, uint32_t seed,
                      const std::vector<RadianceSample>& samples, const SuperSampling& options,
                      std::vector<uint32_t>& cells, std::vector<Vec3>& extra) {
    cells.clear();
    extra.clear();
    const int M = s.M, N = s.N;
    const size_t budget = size_t(std::floor(options.fraction * float(M * N)));
    if (budget == 0 || samples.size() != size_t(M * N)) return;
    // Every cell's luminance once (each is compared with four neighbours).
    Scratch<float> lumScratch;
    std::vector<float>& lum = *lumScratch;
    lum.resize(samples.size());
    double mean = 0;
    for (size_t i = 0; i < samples.size(); ++i) {
        lum[i] = luminance(samples[i].L);
        mean += lum[i];
    }
    mean /= double(M * N);
    const float threshold = options.contrast * float(mean);
    if (!(threshold > 0)) return;
    // Each cell's largest difference from its four neighbours (columns wrap around).
    Scratch<std::pair<float, uint32_t>> contrastScratch;
    std::vector<std::pair<float, uint32_t>>& contrast = *contrastScratch;
    for (int j = 0; j < M; ++j) {
        const float* row = lum.data() + size_t(j) * size_t(N);
        const float* above = j > 0 ? row - N : nullptr;
        const float* below = j + 1 < M ? row + N : nullptr;
        for (int k = 0; k < N; ++k) {
            const float y = row[k];
            float d = std::max(std::fabs(y - row[k == 0 ? N - 1 : k - 1]),
                               std::fabs(y - row[k == N - 1 ? 0 : k + 1]));
            if (above) d = std::max(d, std::fabs(y - above[k]));
            if (below) d = std::max(d, std::fabs(y - below[k]));
            if (d > threshold) contrast.push_back({d, uint32_t(j * N + k)});
        }
    }
    // The largest first; ties by cell, so that the choice is the same everywhere.
    const size_t n = std::min(budget, contrast.size());
    std::partial_sort(contrast.begin(), contrast.begin() + ptrdiff_t(n), contrast.end(),
                      [](const auto& a, const auto& b) {
                          return a.first != b.first ? a.first > b.first : a.second < b.second;
                      });
    contrast.resize(n);
    std::sort(contrast.begin(), contrast.end(),
              [](const auto& a, const auto& b) { return a.second < b.second; });
    for (const auto& [d, cell] : contrast) {
        cells.push_back(cell);
        const int j = int(cell) / N, k = int(cell) % N;
        float z1, z2;
        cellJitter(seed, cell, z1, z2);
        const int q1 = z1 < 0.5f ? 0 : 1, q2 = z2 < 0.5f ? 0 : 1;
        uint32_t h = hash(seed ^ hash(cell * 0x85ebca6bu + 0x27d4eb2fu));
        for (int a = 0; a < 2; ++a)
            for (int b = 0; b < 2; ++b) {
                if (a == q1 && b == q2) continue;  // the first ray's quarter
                const float u = unit(h = hash(h)), v = unit(h = hash(h));
                extra.push_back(
                    cellDirection(frame, s, j, k, (float(a) + u) * 0.5f, (float(b) + v) * 0.5f));
            }
    }
}

void foldSuperSamples(const std::vector<uint32_t>& cells, const std::vector<RadianceSample>& extra,
                      std::vector<RadianceSample>& samples) {
    for (size_t i = 0; i < cells.size() && 3 * i + 2 < extra.size(); ++i) {
        RadianceSample& c = samples[cells[i]];
        // The mean radiance of the four quarters; the first ray's distance stays (the
        // gradients' walls and the harmonic distance keep one distance per cell).
        c.L = 0.25f * (c.L + extra[3 * i].L + extra[3 * i + 1].L + extra[3 * i + 2].L);
    }
}

HemisphereEstimate estimate(const Frame& frame, const Stratification& s,
                            const std::vector<Vec3>& directions,
                            const std::vector<RadianceSample>& samples, float tangentCosine) {
    HemisphereEstimate out;
    const int M = s.M, N = s.N;
    const auto at = [&](int j, int k) -> const RadianceSample& {
        return samples[size_t(j * N + ((k + N) % N))];
    };
    const float inf = std::numeric_limits<float>::infinity();
    Color sum(0.0f);
    Vec3 rotation[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    Vec3 translation[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    Vec3 dominant[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    double inverseSum = 0;
    float minimum = inf;
    std::vector<float> tangents;
    tangents.resize(static_cast<size_t>(M));
    for (int j = 0; j < M; ++j) tangents[size_t(j)] = meanTangent(j, M);
    // sin theta at the boundary between rows j-1 and j (eq. 2.3: sin^2 = j / M), j = 0..M
    std::vector<float> sinBoundaries(static_cast<size_t>(M) + 1);
    for (int j = 0; j <= M; ++j) sinBoundaries[size_t(j)] = std::sqrt(float(j) / float(M));
    for (int k = 0; k < N; ++k) {
        const float phiK = 2.0f * kPi * (float(k) + 0.5f) / float(N);
        const float phiKMinus = 2.0f * kPi * float(k) / float(N);
        // Base-plane vectors (local): u_k along phi_k, v_k along phi_k + pi/2, and v_{k-}
        // along phi_{k-} + pi/2.
        const Vec3 uk(std::cos(phiK), std::sin(phiK), 0.0f);
        const Vec3 vk(-std::sin(phiK), std::cos(phiK), 0.0f);
        const Vec3 vkMinus(-std::sin(phiKMinus), std::cos(phiKMinus), 0.0f);
        Color rotSum(0.0f), uSum(0.0f), vSum(0.0f);
        for (int j = 0; j < M; ++j) {
            const RadianceSample& c = at(j, k);
            sum += c.L;
            const float r = c.r > 0 ? c.r : 1e-30f;
            if (std::isfinite(r)) inverseSum += 1.0 / double(r);
            const Vec3& dir = directions[size_t(j * N + k)];
            const float cosSample = glm::dot(dir, frame.n);
            if (cosSample >= tangentCosine) minimum = std::min(minimum, r);
            for (int ch = 0; ch < 3; ++ch) dominant[ch] += dir * c.L[ch];
            // eq. 2.4: tan(theta_j) L_jk along v_k. The book writes -tan with its Fig. 2.5
            // orientation of v_k; with v_k at phi_k + pi/2 in a right-handed frame the sign is
            // +, so that (n_i x n) . grad of eq. 2.7 is the first-order change (tested).
            rotSum += tangents[size_t(j)] * c.L;
            // eq. 2.5, first term: the wall between rows j-1 and j
            if (j > 0) {
                const float cosB = cosBoundary(j, M), sinB = sinBoundaries[size_t(j)];
                const float rMin = std::min(r, at(j - 1, k).r > 0 ? at(j - 1, k).r : 1e-30f);
                uSum += (cosB * cosB * sinB / rMin) * (c.L - at(j - 1, k).L);
            }
            // eq. 2.5, second term: the wall between columns k-1 and k. The book weighs it by
            // cos theta_j (cos theta_j- - cos theta_j+) / sin theta_jk, the wall's cosine-
            // weighted sweep evaluated at the sample's elevation; here it is integrated over
            // the cell's elevations instead: the wall at theta moves by 1 / (r sin theta)
            // (Appendix B.2), sweeping sin theta dtheta / (r sin theta), so the cosine-weighted
            // change is the integral of cos theta dtheta / r = (sin theta_j+ - sin theta_j-) / r.
            // The same for small cells, and the expectation of the book's term over the jitter
            // in the row at the pole, but without its 1 / sin theta_jk: a jittered sample near
            // the pole made single estimates off by several times the gradient (a split
            // sphere's boundary passing the zenith, 4096 cells: 394% against 1%; test).
            const float rPrev = at(j, k - 1).r > 0 ? at(j, k - 1).r : 1e-30f;
            const float rMin = std::min(r, rPrev);
            vSum += ((sinBoundaries[size_t(j) + 1] - sinBoundaries[size_t(j)]) / rMin) * (c.L - at(j, k - 1).L);
        }
        for (int ch = 0; ch < 3; ++ch) {
            rotation[ch] += vk * rotSum[ch];
            translation[ch] += uk * (2.0f * kPi / float(N)) * uSum[ch] + vkMinus * vSum[ch];
        }
    }
    const float cells = float(M * N);
    out.E = (kPi / cells) * sum;  // eq. 2.2
    for (int ch = 0; ch < 3; ++ch) {
        // The gradients come in the record's frame; the cache keeps them in world space.
        out.rotationGradient[ch] = frame.toWorld((kPi / cells) * rotation[ch]);
        out.translationGradient[ch] = frame.toWorld(translation[ch]);
        float len = glm::length(dominant[ch]);
        out.dominant[ch] = len > 0 ? dominant[ch] / len : Vec3(0.0f);
    }
    out.harmonicDistance = inverseSum > 0 ? float(double(cells) / inverseSum) : inf;  // eq. 2.13
    out.minimumDistance = minimum;                                                   // eq. 2.14
    return out;
}

}  // namespace icache
