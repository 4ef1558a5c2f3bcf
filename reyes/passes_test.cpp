#include "reyes/passes.h"

#include <catch2/catch.hpp>

using namespace reyes;

namespace {
std::vector<PassKind> kinds(const std::vector<RenderPass>& passes) {
    std::vector<PassKind> k;
    for (const RenderPass& p : passes) k.push_back(p.kind);
    return k;
}
}  // namespace

TEST_CASE("a frame without cached indirect light is one final pass", "[passes]") {
    PassSchedule s;  // no shader calls indirectdiffuse or occlusion
    auto passes = schedulePasses(s);
    REQUIRE(kinds(passes) == std::vector<PassKind>{PassKind::Final});
    const RenderPass& f = passes[0];
    CHECK(f.shadesSurfaces);
    CHECK(f.lit);
    CHECK(f.dicesHair);
    CHECK(f.hides);
    CHECK(f.resolvesImage);
    CHECK_FALSE(f.leavesCullDepth);
    CHECK_FALSE(f.leavesVisibleDepth);
}

TEST_CASE("cached indirect light schedules a visibility pass and a prepass", "[passes]") {
    PassSchedule s;
    s.usesCache = true;
    auto passes = schedulePasses(s);
    REQUIRE(kinds(passes) == std::vector<PassKind>{PassKind::Visibility,
                                                   PassKind::IrradiancePrepass, PassKind::Final});
    const RenderPass &v = passes[0], &p = passes[1];
    // The visibility pass only finds where surfaces are, and leaves depths for both uses.
    CHECK_FALSE(v.shadesSurfaces);
    CHECK_FALSE(v.resolvesImage);
    CHECK(v.leavesVisibleDepth);
    CHECK(v.leavesCullDepth);
    CHECK_FALSE(v.dicesHair);
    // After it, the prepass need not sample: its depths stand, but where grids are not opaque.
    CHECK_FALSE(p.hides);
    CHECK_FALSE(p.leavesCullDepth);
    CHECK(p.collectsTranslucent);
    CHECK_FALSE(p.lit);
    CHECK_FALSE(p.dicesHair);
    CHECK_FALSE(p.resolvesImage);
    CHECK(p.shadesSurfaces);
}

TEST_CASE("Option icache chooses the passes", "[passes]") {
    PassSchedule s;
    s.usesCache = true;
    SECTION("no visibility pass: the prepass samples and leaves the frame its cull depths") {
        s.visibilityPass = false;
        auto passes = schedulePasses(s);
        REQUIRE(kinds(passes) ==
                std::vector<PassKind>{PassKind::IrradiancePrepass, PassKind::Final});
        CHECK(passes[0].hides);
        CHECK(passes[0].leavesCullDepth);
        CHECK_FALSE(passes[0].collectsTranslucent);
    }
    SECTION("no pass culling, or the midpoint depth filter: no cull depths, the prepass samples") {
        for (int variant = 0; variant < 2; ++variant) {
            PassSchedule t = s;
            (variant == 0 ? t.passCulling : t.midpointDepth) = variant != 0;
            auto passes = schedulePasses(t);
            REQUIRE(passes.size() == 3);
            CHECK_FALSE(passes[0].leavesCullDepth);
            CHECK(passes[1].hides);
            CHECK_FALSE(passes[1].leavesCullDepth);
        }
    }
    SECTION("no prepass, or no cache: the frame alone") {
        PassSchedule t = s;
        t.prepass = false;
        CHECK(kinds(schedulePasses(t)) == std::vector<PassKind>{PassKind::Final});
        t = s;
        t.cacheEnabled = false;
        CHECK(kinds(schedulePasses(t)) == std::vector<PassKind>{PassKind::Final});
    }
}
