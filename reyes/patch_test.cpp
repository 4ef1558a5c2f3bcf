// Patch edge factors and dicing, without a render: a bilinear patch seen through a flat
// raster (object units times a scale), so every length is known.
#include "reyes/geometry/patch.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "reyes/frame.h"
#include "reyes/geometry/patches.h"
#include "reyes/primvars.h"
#include "reyes/surface.h"

using namespace reyes;

namespace {

class FlatRaster : public TessellationContext {
  public:
    FlatRaster(float pixelsPerUnit, float shadingRate, int gridSize)
        : scale_(pixelsPerUnit), mp_(std::sqrt(shadingRate)), grid_(gridSize) {
        prim_.attrs = std::make_shared<Attributes>();
    }
    Vec3 toRaster(const Vec3& p) const override {
        return Vec3(p.x * scale_, p.y * scale_, p.z + 5);
    }
    float hither() const override { return 0.1f; }
    float micropolygonLength() const override { return mp_; }
    int gridSize() const override { return grid_; }
    const Attributes& attributes() const override { return *prim_.attrs; }
    const PrimitiveContext& primitive() const override { return prim_; }
    void push(std::unique_ptr<Surface> s) override { splits.push_back(std::move(s)); }
    void push(std::unique_ptr<DicedGrid> g) override { grids.push_back(std::move(g)); }
    void push(std::vector<FramePrimitive>) override {}

    std::vector<std::unique_ptr<Surface>> splits;
    std::vector<std::unique_ptr<DicedGrid>> grids;

  private:
    float scale_, mp_;
    int grid_;
    PrimitiveContext prim_;
};

// The bilinear patch [0, w] x [0, h] at z (object units), its surfaces as made for the frame.
std::vector<std::unique_ptr<Surface>> rectangle(float w, float h, float z0 = 0, float z1 = 0) {
    PatchMeshInput in;
    in.nu = in.nv = 2;
    in.points = {{Vec4(0, 0, z0, 1), Vec4(w, 0, z0, 1), Vec4(0, h, z1, 1), Vec4(w, h, z1, 1)}};
    in.primvars = std::make_shared<Primvars>();
    std::vector<std::unique_ptr<Surface>> out;
    makePatchMesh(std::move(in))->emit(out, EmitContext{});
    return out;
}

// Tessellates until only grids are left: how many micropolygons, the largest grid.
void diceAll(std::vector<std::unique_ptr<Surface>> queue, FlatRaster& ctx, size_t& micropolygons,
             int& largest, int& splits) {
    micropolygons = 0;
    largest = 0;
    splits = 0;
    while (!queue.empty()) {
        auto s = std::move(queue.back());
        queue.pop_back();
        s->tessellate(ctx);
        if (!ctx.splits.empty()) ++splits;
        for (auto& c : ctx.splits) queue.push_back(std::move(c));
        ctx.splits.clear();
        for (auto& g : ctx.grids) {
            micropolygons += size_t(g->nu) * size_t(g->nv);
            largest = std::max(largest, g->nu * g->nv);
        }
        ctx.grids.clear();
    }
}

}  // namespace

TEST_CASE("a patch dices into raster length over micropolygon length per edge", "[patch]") {
    SECTION("10 x 4 pixels at ShadingRate 1: one grid of 10 x 4") {
        FlatRaster ctx(1, 1, 256);
        auto s = rectangle(10, 4);
        REQUIRE(s.size() == 1);
        s[0]->tessellate(ctx);
        REQUIRE(ctx.grids.size() == 1);
        CHECK(ctx.grids[0]->nu == 10);
        CHECK(ctx.grids[0]->nv == 4);
    }
    SECTION("ShadingRate 4: micropolygons 2 pixels across") {
        FlatRaster ctx(1, 4, 256);
        auto s = rectangle(10, 4);
        s[0]->tessellate(ctx);
        REQUIRE(ctx.grids.size() == 1);
        CHECK(ctx.grids[0]->nu == 5);
        CHECK(ctx.grids[0]->nv == 2);
    }
    SECTION("lengths round up, and an edge gets at least one segment") {
        FlatRaster ctx(1, 1, 256);
        auto s = rectangle(10.5f, 0.2f);
        s[0]->tessellate(ctx);
        REQUIRE(ctx.grids.size() == 1);
        CHECK(ctx.grids[0]->nu == 11);
        CHECK(ctx.grids[0]->nv == 1);
    }
}

TEST_CASE("a patch larger than a grid splits into grids that keep the edge factors", "[patch]") {
    FlatRaster ctx(1, 1, 256);
    size_t micropolygons = 0;
    int largest = 0, splits = 0;
    diceAll(rectangle(40, 40), ctx, micropolygons, largest, splits);
    CHECK(splits > 0);
    CHECK(largest <= 256);
    // Every split edge keeps the 40 segments of its parent: 40 x 40 micropolygons in all.
    CHECK(micropolygons == 1600);
}

TEST_CASE("a patch crossing the eye plane is split, not diced", "[patch]") {
    FlatRaster ctx(1, 1, 256);
    auto s = rectangle(4, 4, 0, -10);  // one edge at z = -10: raster depth -5, before hither
    s[0]->tessellate(ctx);
    CHECK(ctx.grids.empty());
    CHECK(ctx.splits.size() == 2);
}
