// Blobby surfaces: the field's iso-surface polygonized on a lattice pruned by the field's
// bounds, its points projected onto the surface at every motion key, diced as polygons; and
// the RIB request's builder. The field itself is blobby_field.cpp.
#include "reyes/geometry/blobby.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include "reyes/geometry/geometry.h"
#include "reyes/geometry/polygons.h"
#include "reyes/primvars.h"

namespace reyes {

namespace {

constexpr float T = BlobbyField::kThreshold;

}  // namespace

BlobbyMesh polygonizeBlobby(const BlobbyField& field, const Bound3& box, float h) {
    BlobbyMesh out;
    if (box.empty() || !(h > 0.0f)) return out;
    int n[3];
    for (int a = 0; a < 3; ++a) n[a] = std::max(1, int(std::ceil((box.max[a] - box.min[a]) / h)));
    const Vec3 origin = box.min;
    auto lattice = [&](int i, int j, int k) {
        return Vec3(origin.x + h * float(i), origin.y + h * float(j), origin.z + h * float(k));
    };
    auto cellKey = [&](int i, int j, int k) {
        return (uint64_t(uint32_t(i)) << 42) | (uint64_t(uint32_t(j)) << 21) |
               uint64_t(uint32_t(k));
    };
    std::unordered_map<uint64_t, int> vertexOf;
    struct Crossing {
        int axis;
        int p[3];
        bool startInside;
    };
    std::vector<Crossing> crossings;
    constexpr int kLeaf = 8;
    int top = 1;
    while (top < std::max({n[0], n[1], n[2]})) top *= 2;
    std::vector<uint32_t> active;
    std::vector<float> values;

    // Depth-first over power-of-two blocks of cells; a block whose field range misses the
    // threshold holds no surface.
    struct Block {
        int x, y, z, size;
    };
    std::vector<Block> stack{{0, 0, 0, top}};
    while (!stack.empty()) {
        Block b = stack.back();
        stack.pop_back();
        if (b.x >= n[0] || b.y >= n[1] || b.z >= n[2]) continue;
        const int e[3] = {std::min(b.x + b.size, n[0]), std::min(b.y + b.size, n[1]),
                          std::min(b.z + b.size, n[2])};
        Bound3 bb(lattice(b.x, b.y, b.z), lattice(e[0], e[1], e[2]));
        BlobbyField::Interval r = field.range(bb);
        if (!(r.lo <= T && r.hi >= T)) continue;
        if (b.size > kLeaf) {
            int s = b.size / 2;
            for (int c = 7; c >= 0; --c)
                stack.push_back(
                    {b.x + (c & 1 ? s : 0), b.y + (c & 2 ? s : 0), b.z + (c & 4 ? s : 0), s});
            continue;
        }
        field.activeLeaves(bb, active);
        const int sx = e[0] - b.x + 1, sy = e[1] - b.y + 1, sz = e[2] - b.z + 1;
        values.resize(size_t(sx) * size_t(sy) * size_t(sz));
        auto at = [&](int i, int j, int k) -> float& {
            return values[(size_t(k - b.z) * size_t(sy) + size_t(j - b.y)) * size_t(sx) +
                          size_t(i - b.x)];
        };
        for (int k = b.z; k <= e[2]; ++k)
            for (int j = b.y; j <= e[1]; ++j)
                for (int i = b.x; i <= e[0]; ++i)
                    at(i, j, k) = field.value(lattice(i, j, k), active);
        out.evaluated += values.size();
        // A vertex in every cell the surface crosses: the mean of its edges' crossings.
        static const int kEdges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                          {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
        for (int k = b.z; k < e[2]; ++k)
            for (int j = b.y; j < e[1]; ++j)
                for (int i = b.x; i < e[0]; ++i) {
                    float c[8];
                    int inside = 0;
                    for (int q = 0; q < 8; ++q) {
                        c[q] = at(i + (q & 1), j + (q >> 1 & 1), k + (q >> 2 & 1));
                        inside += c[q] > T;
                    }
                    if (inside == 0 || inside == 8) continue;
                    Vec3 sum(0.0f);
                    int count = 0;
                    for (const auto& ed : kEdges) {
                        float a = c[ed[0]], bv = c[ed[1]];
                        if ((a > T) == (bv > T)) continue;
                        float t = (T - a) / (bv - a);
                        Vec3 pa(float(ed[0] & 1), float(ed[0] >> 1 & 1), float(ed[0] >> 2 & 1));
                        Vec3 pb(float(ed[1] & 1), float(ed[1] >> 1 & 1), float(ed[1] >> 2 & 1));
                        sum += pa + (pb - pa) * t;
                        ++count;
                    }
                    Vec3 local = sum / float(count);
                    Vec3 p = lattice(i, j, k) + local * h;
                    vertexOf.emplace(cellKey(i, j, k), int(out.P.size()));
                    out.P.push_back(p);
                }
        // The lattice edges this block owns (starting inside it, away from the lattice's
        // outer faces) where the field crosses the threshold: one quad each.
        for (int axis = 0; axis < 3; ++axis) {
            const int u = (axis + 1) % 3, w = (axis + 2) % 3;
            const int lo[3] = {b.x, b.y, b.z};
            int from[3], to[3];
            for (int a = 0; a < 3; ++a) {
                from[a] = a == axis ? lo[a] : std::max(1, lo[a]);
                to[a] = e[a];  // exclusive
            }
            (void)u;
            (void)w;
            for (int k = from[2]; k < to[2]; ++k)
                for (int j = from[1]; j < to[1]; ++j)
                    for (int i = from[0]; i < to[0]; ++i) {
                        int p[3] = {i, j, k};
                        int q[3] = {i, j, k};
                        q[axis] += 1;
                        bool ia = at(p[0], p[1], p[2]) > T, ib = at(q[0], q[1], q[2]) > T;
                        if (ia == ib) continue;
                        crossings.push_back({axis, {i, j, k}, ia});
                    }
        }
    }
    for (const Crossing& c : crossings) {
        const int u = (c.axis + 1) % 3, w = (c.axis + 2) % 3;
        // The four cells around the edge, counter-clockwise about +axis.
        const int du[4] = {-1, 0, 0, -1}, dw[4] = {-1, -1, 0, 0};
        std::array<int, 4> quad{};
        bool ok = true;
        for (int m = 0; m < 4 && ok; ++m) {
            int cell[3] = {c.p[0], c.p[1], c.p[2]};
            cell[u] += du[m];
            cell[w] += dw[m];
            auto it = vertexOf.find(cellKey(cell[0], cell[1], cell[2]));
            if (it == vertexOf.end())
                ok = false;
            else
                quad[size_t(m)] = it->second;
        }
        if (!ok) continue;
        // Outward is from inside to outside: +axis when the edge starts inside.
        if (!c.startInside) std::swap(quad[1], quad[3]);
        out.quads.push_back(quad);
    }
    return out;
}

namespace {

// Moves mesh points onto the iso-surface of each key's field.
class BlobbyProjection : public SurfaceProjection {
  public:
    BlobbyProjection(std::shared_ptr<const std::vector<BlobbyField>> fields, float cell)
        : fields_(std::move(fields)), cell_(cell) {}
    void project(Vec3* P, size_t n, size_t key, Vec3* dPdu, Vec3* dPdv, Vec3* Ng) const override {
        const BlobbyField& f = (*fields_)[std::min(key, fields_->size() - 1)];
        for (size_t i = 0; i < n; ++i) {
            P[i] = projectToBlobby(f, P[i], cell_);
            if (!dPdu && !dPdv && !Ng) continue;
            Vec3 g;
            f.value(P[i], g);
            float len = glm::length(g);
            if (!(len > 0.0f)) continue;
            Vec3 outward = -g / len;
            if (dPdu) dPdu[i] -= outward * glm::dot(outward, dPdu[i]);
            if (dPdv) dPdv[i] -= outward * glm::dot(outward, dPdv[i]);
            if (Ng) Ng[i] = outward * std::max(glm::length(Ng[i]), 1e-30f);
        }
    }
    float reach() const override { return 2.0f * cell_; }

  private:
    std::shared_ptr<const std::vector<BlobbyField>> fields_;
    float cell_;
};

struct BlobbyData {
    BlobbyInput input;
    std::shared_ptr<const std::vector<BlobbyField>> fields;
    Bound3 bound;
    float smallest = 0;
};

class BlobbySurface : public Surface {
  public:
    explicit BlobbySurface(std::shared_ptr<const BlobbyData> data) : data_(std::move(data)) {}
    Bound3 bound() const override { return data_->bound; }
    void tessellate(TessellationContext& ctx) const override;

  private:
    std::shared_ptr<const BlobbyData> data_;
};

// Lattice cells span this many micropolygon lengths on screen: their quads dice into grids of
// about this many micropolygons a side, projected onto the true surface.
constexpr float kCellMicropolygons = 4.0f;
constexpr int kMaxCellsPerAxis = 512;

void BlobbySurface::tessellate(TessellationContext& ctx) const {
    const BlobbyData& d = *data_;
    const Bound3& box = d.bound;
    if (box.empty()) return;
    // Raster length per object-space length, largest where the camera sees the bound.
    const float diag = box.diagonal();
    const float delta = 1e-3f * diag;
    float perUnit = 0;
    for (int c = 0; c <= 8; ++c) {
        Vec3 p = c < 8 ? box.corner(c) : (box.min + box.max) * 0.5f;
        for (int a = 0; a < 3; ++a) {
            Vec3 q[2] = {p, p};
            q[1][a] += delta;
            float m = ctx.measure(q, 2);
            if (m >= 0) perUnit = std::max(perUnit, m / delta);
        }
    }
    float extent = std::max({box.max.x - box.min.x, box.max.y - box.min.y, box.max.z - box.min.z});
    float cell =
        perUnit > 0 ? kCellMicropolygons * ctx.micropolygonLength() / perUnit : extent / 32;
    // No blob may fall between the lattice's samples (a blob of radius r holds a sample when
    // cells are under 1.15 r), down to blobs of about a micropolygon; at least 16 cells across.
    if (d.smallest > 0) cell = std::max(std::min(cell, d.smallest), 0.5f * cell);
    cell = std::min(cell, extent / 16);
    cell = std::max(cell, extent / float(kMaxCellsPerAxis));
    if (!(cell > 0.0f)) return;

    const std::vector<BlobbyField>& fields = *d.fields;
    BlobbyMesh mesh = polygonizeBlobby(fields[0], box, cell);
    if (mesh.quads.empty()) return;
    for (Vec3& p : mesh.P) p = projectToBlobby(fields[0], p, cell);

    PolygonMeshInput in;
    for (const auto& q : mesh.quads) in.faces.push_back({{q[0], q[1], q[2], q[3]}});
    in.P.push_back(mesh.P);
    for (size_t k = 1; k < fields.size(); ++k) {
        std::vector<Vec3> moved(mesh.P.size());
        for (size_t i = 0; i < moved.size(); ++i)
            moved[i] = projectToBlobby(fields[k], fields[0].follow(fields[k], mesh.P[i]), cell);
        in.P.push_back(std::move(moved));
    }
    in.keyTimes = d.input.keyTimes;
    in.projection = std::make_shared<BlobbyProjection>(d.fields, cell);

    // Primitive variables: per-leaf values blend by the leaves' fields at each vertex.
    auto pv = std::make_shared<Primvars>();
    if (d.input.primvars) {
        const BlobbyField& f = fields[0];
        const std::vector<size_t> valued = f.valuedLeaves(d.input.nleaf);
        std::vector<int32_t> slot(f.leaves(), -1);  // leaf -> its place among the values
        for (size_t j = 0; j < valued.size(); ++j) slot[valued[j]] = int32_t(j);
        std::vector<Primvars::Var> blended;
        std::vector<const Primvars::Var*> sources;
        std::vector<size_t> mpoints;  // indices in `blended`
        for (const Primvars::Var& var : d.input.primvars->vars) {
            Primvars::Var out = var;
            const StorageClass sc = var.decl.storage;
            if (sc == StorageClass::FaceVarying || sc == StorageClass::FaceVertex) continue;
            if (sc == StorageClass::Uniform) out.decl.storage = StorageClass::Constant;
            if (sc == StorageClass::Vertex || sc == StorageClass::Varying) {
                if (!var.strings.empty() || var.values.size() != valued.size() * size_t(var.size))
                    continue;
                out.decl.storage = StorageClass::Varying;
                if (var.decl.type == ParamType::MPoint && var.size == 16) {
                    // PRMan's mpoint: each blob's value is a coordinate system; the point is
                    // taken into it from the blob's own space, and the results blend.
                    out.decl.type = ParamType::Point;
                    out.size = 3;
                    mpoints.push_back(blended.size());
                }
                out.values.assign(mesh.P.size() * size_t(out.size), 0.0f);
                blended.push_back(std::move(out));
                sources.push_back(&var);
                continue;
            }
            pv->vars.push_back(std::move(out));
        }
        std::vector<std::pair<uint32_t, float>> w;
        for (size_t v = 0; v < mesh.P.size() && !blended.empty(); ++v) {
            f.leafWeights(mesh.P[v], w);
            float sum = 0;
            for (auto& [leaf, x] : w) sum += slot[leaf] >= 0 ? x : 0.0f;
            for (size_t b = 0; b < blended.size(); ++b) {
                if (std::find(mpoints.begin(), mpoints.end(), b) != mpoints.end()) {
                    Vec3 sum3(0.0f);
                    float total = 0;
                    for (auto& [leaf, x] : w) {
                        Mat4 toBlob;
                        if (slot[leaf] < 0 || !f.leafToBlob(leaf, toBlob)) continue;
                        std::array<float, 16> m{};
                        std::copy_n(&sources[b]->values[size_t(slot[leaf]) * 16], 16, m.begin());
                        sum3 += x * transformPoint(fromRib(m), transformPoint(toBlob, mesh.P[v]));
                        total += x;
                    }
                    Vec3 ref = total > 0 ? sum3 / total : mesh.P[v];
                    std::copy_n(&ref.x, 3, &blended[b].values[v * 3]);
                    continue;
                }
                const int size = sources[b]->size;
                float* dst = &blended[b].values[v * size_t(size)];
                if (!(sum > 0.0f)) {  // no blob reaches it: the plain mean
                    for (size_t j = 0; j < valued.size(); ++j)
                        for (int c = 0; c < size; ++c)
                            dst[c] += sources[b]->values[j * size_t(size) + size_t(c)] /
                                      float(valued.size());
                    continue;
                }
                for (auto& [leaf, x] : w) {
                    if (slot[leaf] < 0) continue;
                    const float* src = &sources[b]->values[size_t(slot[leaf]) * size_t(size)];
                    for (int c = 0; c < size; ++c) dst[c] += x / sum * src[c];
                }
            }
        }
        for (auto& b : blended) pv->vars.push_back(std::move(b));
    }
    in.primvars = pv;
    std::vector<std::unique_ptr<Surface>> surfaces;
    makePolygonMesh(std::move(in))->emit(surfaces, EmitContext{});
    for (auto& s : surfaces) {
        s->depth = depth + 1;
        ctx.push(std::move(s));
    }
}

class BlobbyFactory : public PrimitiveFactory {
  public:
    explicit BlobbyFactory(std::shared_ptr<const BlobbyData> data) : data_(std::move(data)) {}
    void emit(std::vector<std::unique_ptr<Surface>>& out, const EmitContext&) const override {
        if (!data_->bound.empty()) out.push_back(std::make_unique<BlobbySurface>(data_));
    }
    bool bound(Bound3& out) const override {
        out = data_->bound;
        return true;
    }

  private:
    std::shared_ptr<const BlobbyData> data_;
};

}  // namespace

std::shared_ptr<PrimitiveFactory> makeBlobby(BlobbyInput input,
                                             std::vector<std::string>& warnings) {
    auto data = std::make_shared<BlobbyData>();
    auto fields = std::make_shared<std::vector<BlobbyField>>();
    for (const auto& floats : input.floats) {
        fields->emplace_back(input.code, floats, input.strings, &warnings);
        data->bound.extend(fields->back().bound());
    }
    if (fields->empty())
        fields->emplace_back(input.code, std::vector<float>{}, input.strings, &warnings);
    data->fields = fields;
    data->smallest = kInfinity;
    for (const BlobbyField& f : *fields)
        if (f.smallestFeature() > 0) data->smallest = std::min(data->smallest, f.smallestFeature());
    if (data->smallest == kInfinity) data->smallest = 0;
    data->input = std::move(input);
    if (data->bound.empty())
        warnings.push_back(
            "Blobby: no ellipsoid or segment blob bounds the surface; nothing is drawn");
    return std::make_shared<BlobbyFactory>(data);
}

// ---- The RIB request's builder (the geometry table's row, table.cpp).
// Blobby (RISpec 3.2 §5.7): implicit surfaces of blended blobs. Every sample has the same code;
// its floats move the blobs.

void buildBlobby(GeometrySink& sink, const GeometrySamples& samples) {
    const Request& first = samples.first();
    BlobbyInput in;
    in.nleaf = samples.arg("nleaf").i;
    in.code = samples.arg("code").ints;
    in.strings = samples.arg("strings").strings;
    const std::vector<float>& floats = samples.arg("floats").floats;
    for (size_t k = 0; k < samples.count(); ++k) {
        if (samples.arg("code", k).ints != in.code ||
            samples.arg("floats", k).floats.size() != floats.size()) {
            sink.warnOnce(
                "Blobby: the samples of a motion block differ in their code; using the first");
            in.floats = {floats};
            break;
        }
        in.floats.push_back(samples.arg("floats", k).floats);
    }
    in.keyTimes = in.floats.size() == samples.count() ? samples.times() : std::vector<float>{0.0f};
    in.primvars = std::make_shared<Primvars>(first.params, sink.colorSamples());
    sink.setLocation(first.loc);
    std::vector<std::string> warnings;
    auto factory = makeBlobby(std::move(in), warnings);
    for (const std::string& w : warnings) sink.warnOnce(w);
    sink.add(std::move(factory));
}

}  // namespace reyes
