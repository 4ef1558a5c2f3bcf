#include <catch2/catch.hpp>
#include <random>

#include "reyes/trace_scene.h"

using namespace reyes;

TEST_CASE("an area light's guided triangle search picks what halving picks", "[light]") {
    // A strip of 500 triangles of areas from 1 to 50: the guide (finish()) must give every
    // u1 the triangle the search by halving gives, the edges of the steps and the ends too.
    LightShape guided;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> size(1.0f, 50.0f);
    float x = 0;
    for (int t = 0; t < 500; ++t) {
        const float w = size(rng);
        guided.P.insert(guided.P.end(), {Vec3(x, 0, 0), Vec3(x + w, 0, 0), Vec3(x, 2, 0)});
        guided.N.push_back(Vec3(0, 0, 1));
        x += w;
        guided.area += w;
        guided.cdf.push_back(guided.area);
    }
    LightShape halving = guided;
    guided.finish();
    REQUIRE(guided.guide.size() == 500);
    std::vector<float> us = {0.0f, 1e-7f, 0.5f, 0.999999f, std::nextafter(1.0f, 0.0f)};
    for (int k = 0; k <= 500; ++k) {
        us.push_back(float(k) / 500.0f);
        us.push_back(std::nextafter(float(k) / 500.0f, 0.0f));
    }
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (int i = 0; i < 20000; ++i) us.push_back(unit(rng));
    size_t differ = 0;
    for (float u1 : us) {
        Vec3 pg, ng, ph, nh;
        guided.sample(u1, 0.3f, pg, ng);
        halving.sample(u1, 0.3f, ph, nh);
        differ += pg != ph;
    }
    CHECK(differ == 0);
}
