// Previews (book chapter 5) against the final render: the splatted irradiance over the trace
// scene's G-buffer must match what the two-pass REYES render computes at the same pixels.
#include <tbb/global_control.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "reyes/preview_render.h"
#include "tests/support/render.h"

using namespace reyes;
using reyes::test::render;
using reyes::test::TempDir;

namespace {

// The Cornell-style box of the irradiance tests, with a shader whose Ci is the indirect light
// E / pi alone (Cs 1 on the surface itself, the walls' colours seen by the rays).
std::string cornell(const std::string& folder, int res, int samples, float accuracy) {
    char buf[2048];
    std::snprintf(buf, sizeof buf,
                  "Option \"searchpath\" \"shader\" [\"%s:@\"]\n"
                  "Option \"icache\" \"float accuracy\" [%g]\n"
                  "Format %d %d 1\nPixelSamples 1 1\nPixelFilter \"box\" 1 1\nHider \"hidden\" \"int jitter\" [0]\n"
                  "Projection \"perspective\" \"fov\" [45]\n"
                  "Translate 0 0 3\nWorldBegin\n"
                  "LightSource \"pointlight\" 1 \"from\" [0.3 0.1 -0.2] \"intensity\" [0.6] "
                  "\"shadowname\" [\"raytrace\"]\n"
                  "Surface \"indirectonly\" \"samples\" [%d] \"tinted\" [0]\n"
                  "%sWorldEnd\n",
                  folder.c_str(), accuracy, res, res, samples, reyes::test::boxWalls().c_str());
    return buf;
}

std::string writeShader(const TempDir& dir) {
    return reyes::test::shaderPath(dir);
}

struct Previewed {
    std::vector<PreviewResult> frames;
    std::string diagnostics;
    int errors = 0;
};

Previewed previewScene(const std::string& rib, const PreviewOptions& options) {
    Previewed out;
    RenderSettings settings;
    out.errors = reyes::test::parseFrames(
        rib, [&](FrameScene& frame, Diagnostics& diag) { out.frames.push_back(renderPreview(frame, diag, settings, options)); },
        out.diagnostics);
    return out;
}

// The preview's E / pi against the final render's Ci (its indirect light) at the pixels both
// see and `include` accepts: relative RMSE, the ratio of mean levels, and the pixel count.
struct Comparison {
    double rmse = 0, levelRatio = 0;
    size_t pixels = 0;
};
Comparison compare(const FrameBuffer& f, const PreviewResult& p,
                   const std::function<bool(int, int)>& include = nullptr) {
    double sum2 = 0, level = 0, mine = 0;
    size_t n = 0;
    for (int y = 0; y < f.height(); ++y)
        for (int x = 0; x < f.width(); ++x) {
            const size_t i = size_t(y) * size_t(f.width()) + size_t(x);
            if (!p.gbuffer.valid[i] || f.pixel(x, y)[3] < 1 || (include && !include(x, y))) continue;
            for (int c = 0; c < 3; ++c) {
                const double reference = f.pixel(x, y)[c], estimate = double(p.image.irradiance[i][c]) / M_PI;
                sum2 += (estimate - reference) * (estimate - reference);
                level += reference;
                mine += estimate;
                ++n;
            }
        }
    Comparison c;
    c.pixels = n / 3;
    if (n == 0 || !(level > 0)) return c;
    c.rmse = std::sqrt(sum2 / double(n)) / (level / double(n));
    c.levelRatio = mine / level;
    return c;
}

}  // namespace

TEST_CASE("the preview of the Cornell box matches the final IC render within 3% of the indirect level",
          "[preview][irradiance]") {
    // At 512 x 512 (about 20 s): at 96 x 96 a third of the pixels straddle a crease or a
    // silhouette, where the two differ by construction (below), and the whole image is 4.3%
    // apart; 3.2% at 256, 2.6% at 512.
    TempDir dir("preview");
    const std::string rib = cornell(writeShader(dir), 512, 1024, 0.15f);
    auto final = render(rib);
    PreviewOptions po;
    po.samples = 1024;
    po.splatter = preview::SplatterChoice::OpenGL;  // the GL path end to end (llvmpipe in CI)
    auto quick = previewScene(rib, po);
    INFO(final.diagnostics << quick.diagnostics);
    REQUIRE(final.errors == 0);
    REQUIRE(quick.errors == 0);
    REQUIRE(quick.frames.size() == 1);
    const PreviewResult& p = quick.frames[0];
    INFO(p.splatter << ": " << p.records << " records");
    CHECK(p.splatter.rfind("OpenGL: ", 0) == 0);
    CHECK(p.image.uncovered == 0);
    CHECK(p.fill.created == p.records);
    // Crease and silhouette pixels (a neighbour on another surface: another normal, or a jump
    // in distance) differ by construction: the preview point-samples the pixel centre, REYES
    // shades micropolygon vertices up to a pixel away. They are also measured apart.
    const preview::GBuffer& g = p.gbuffer;
    auto interior = [&](int x, int y) {
        const size_t i = size_t(y) * size_t(g.view.width) + size_t(x);
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const int xx = x + dx, yy = y + dy;
                if (xx < 0 || yy < 0 || xx >= g.view.width || yy >= g.view.height) return false;
                const size_t j = size_t(yy) * size_t(g.view.width) + size_t(xx);
                if (!g.valid[j] || glm::dot(g.N[i], g.N[j]) < 0.95f) return false;
                if (glm::length(g.P[i] - g.P[j]) > 0.1f) return false;
            }
        return true;
    };
    const Comparison all = compare(final.image(), p), inside = compare(final.image(), p, interior);
    INFO("relative RMSE " << inside.rmse << " over " << inside.pixels << " pixels off creases and silhouettes, "
                          << all.rmse << " over all " << all.pixels);
    REQUIRE(inside.pixels > 0);
    CHECK(double(inside.pixels) > 0.9 * double(all.pixels));
    CHECK(inside.rmse < 0.02);
    CHECK(all.rmse < 0.03);
}

TEST_CASE("a preview over a REYES G-buffer from the final render's records matches it",
          "[preview][irradiance]") {
    // The same records both ways (the final render's cache file, splatted over the frame's
    // own visible points): what is left is splatting against octree queries at REYES grid
    // vertices.
    TempDir dir("preview_reyes");
    std::string rib = cornell(writeShader(dir), 96, 1024, 0.15f);
    const std::string cacheFile = (dir.path / "box.icache").string();
    rib.insert(0, "Option \"icache\" \"string file\" [\"" + cacheFile + "\"] \"string mode\" [\"w\"]\n");
    auto final = render(rib);
    PreviewOptions po;
    po.gbuffer = GBufferSource::Reyes;
    po.cacheFile = cacheFile;
    auto quick = previewScene(rib, po);
    INFO(final.diagnostics << quick.diagnostics);
    REQUIRE(final.errors == 0);
    REQUIRE(quick.errors == 0);
    REQUIRE(quick.frames.size() == 1);
    const PreviewResult& p = quick.frames[0];
    CHECK(p.gbufferSource == "reyes");
    CHECK(p.loadedRecords > 100);
    INFO(p.fill.created << " records made beside " << p.loadedRecords << " loaded");
    CHECK(p.fill.created < p.loadedRecords / 10);  // the prepass reads at a, the frame at 1.5 a
    const Comparison c = compare(final.image(), p);
    INFO("relative RMSE " << c.rmse << " over all " << c.pixels << " pixels");
    REQUIRE(c.pixels > 0);
    CHECK(c.rmse < 0.03);
}

TEST_CASE("the rasterised G-buffer sees what the traced one sees", "[preview][gl]") {
    TempDir dir("preview_gbuffer");
    const std::string rib = cornell(writeShader(dir), 96, 64, 0.3f);
    PreviewOptions po;
    po.samples = 64;
    po.gbuffer = GBufferSource::Rays;
    auto traced = previewScene(rib, po);
    po.gbuffer = GBufferSource::OpenGL;
    auto rasterised = previewScene(rib, po);
    INFO(traced.diagnostics << rasterised.diagnostics);
    REQUIRE(traced.frames.size() == 1);
    REQUIRE(rasterised.frames.size() == 1);
    const PreviewResult &a = traced.frames[0], &b = rasterised.frames[0];
    CHECK(a.gbufferSource == "rays");
    CHECK(b.gbufferSource.rfind("OpenGL: ", 0) == 0);
    size_t validA = 0, differ = 0, far = 0, shadeDiffers = 0;
    float worst = 0;
    for (size_t i = 0; i < a.gbuffer.size(); ++i) {
        validA += a.gbuffer.valid[i];
        if (a.gbuffer.valid[i] != b.gbuffer.valid[i]) {
            ++differ;
            continue;
        }
        if (!a.gbuffer.valid[i]) continue;
        // Pixels on a crease or silhouette may see the other surface: counted, not failed.
        // Elsewhere the two agree to a small part of the pixel's footprint (the rasteriser's
        // fixed-point positions and interpolated barycentrics against Embree's).
        const float z = Vec3(a.gbuffer.view.worldToCamera * glm::vec4(a.gbuffer.P[i], 1.0f)).z;
        worst = std::max(worst, glm::length(a.gbuffer.P[i] - b.gbuffer.P[i]) / a.gbuffer.view.pixelSize(z));
        // On a crease the two may take the point on either wall, a pixel's fraction apart
        // (the box's edges): the other surface, by its normal.
        if (glm::length(a.gbuffer.P[i] - b.gbuffer.P[i]) > 0.05f * a.gbuffer.view.pixelSize(z) ||
            glm::dot(a.gbuffer.N[i], b.gbuffer.N[i]) < 0.5f) {
            ++far;
            continue;
        }
        if (glm::dot(a.gbuffer.N[i], b.gbuffer.N[i]) < 0.999f ||
            glm::length(a.gbuffer.albedo[i] - b.gbuffer.albedo[i]) > 1e-4f ||
            glm::length(a.gbuffer.direct[i] - b.gbuffer.direct[i]) > 1e-3f * (1 + glm::length(a.gbuffer.direct[i])))
            ++shadeDiffers;
    }
    INFO(validA << " valid pixels: " << differ << " differ in coverage, " << far << " see another point, "
                << shadeDiffers << " are shaded differently; worst distance " << worst << " pixels");
    CHECK(validA > a.gbuffer.size() * 9 / 10);
    CHECK(differ < validA / 200);
    CHECK(far < validA / 50);
    CHECK(shadeDiffers < validA / 200);
    CHECK(b.image.uncovered == 0);
}

TEST_CASE("records by rasterised hemispheres (§5.3) give the Cornell box's indirect light", "[preview][plane][gl]") {
    TempDir dir("preview_plane");
    const std::string rib = cornell(writeShader(dir), 64, 1024, 0.25f);
    auto final = render(rib);
    PreviewOptions po;
    po.planeSampling = true;
    auto quick = previewScene(rib, po);
    INFO(final.diagnostics << quick.diagnostics);
    REQUIRE(quick.frames.size() == 1);
    const PreviewResult& p = quick.frames[0];
    CHECK(p.image.uncovered == 0);
    const Comparison c = compare(final.image(), p);
    REQUIRE(c.pixels > 0);
    WARN("plane-sampled preview vs the final IC render: mean level ratio " << c.levelRatio << ", relative RMSE "
                                                                           << c.rmse << " (" << p.records << " records)");
    CHECK(c.levelRatio == Approx(1.0).epsilon(0.05));
    CHECK(c.rmse < 0.12);
}

TEST_CASE("a preview runs the scene's own shaders: its level is the final render's",
          "[preview][irradiance]") {
    // indirectmatte with Kd 0.8 (its direct light and its cached indirect light, both times Kd):
    // the preview shades every visible point with it, indirectdiffuse() reading the preview's
    // records. Every surface as a matte of Kd 1 instead (what the preview did before) is
    // brighter by about 1 / 0.8 (measured: 1.0004 and 1.25).
    const std::string rib =
        "Option \"icache\" \"float accuracy\" [0.25]\n"
        "Format 128 128 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
        "Translate 0 0 3\nWorldBegin\n"
        "LightSource \"pointlight\" 1 \"from\" [0.3 0.1 -0.2] \"intensity\" [0.6] \"shadowname\" "
        "[\"raytrace\"]\n"
        "Surface \"indirectmatte\" \"Kd\" [0.8] \"samples\" [256]\n" +
        reyes::test::boxWalls() + "WorldEnd\n";
    auto final = render(rib);
    PreviewOptions shaded, matte;
    matte.shadeSurfaces = false;
    auto a = previewScene(rib, shaded), b = previewScene(rib, matte);
    REQUIRE(final.errors == 0);
    REQUIRE(a.errors == 0);
    REQUIRE(b.errors == 0);
    const PreviewResult &p = a.frames.at(0), &q = b.frames.at(0);
    CHECK(p.shaded);
    CHECK_FALSE(q.shaded);
    auto mean = [](const PreviewResult& r) {
        double s = 0;
        for (size_t i = 0; i < r.image.radiance.size(); ++i)
            s += r.image.radiance[i].x + r.image.radiance[i].y + r.image.radiance[i].z;
        return s / double(r.image.radiance.size());
    };
    double f = 0;
    const FrameBuffer& fb = final.image();
    for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 128; ++x)
            f += fb.pixel(x, y)[0] + fb.pixel(x, y)[1] + fb.pixel(x, y)[2];
    f /= 128.0 * 128.0;
    const double ratio = mean(p) / f, matteRatio = mean(q) / f;
    CAPTURE(ratio, matteRatio);
    CHECK(ratio == Approx(1.0).epsilon(0.02));
    CHECK(matteRatio > 1.15);
    // Its samples (one per pixel centre) reconstructed by the frame's filter are nearer the
    // final's filtered pixels than the samples themselves (measured: 1.8% against 2.4%; 3.2%
    // against 5.1% before edge pixels were shaded at several points), and
    // the same whatever the threads (its records are made in parallel batches).
    PreviewOptions unfiltered;
    unfiltered.filterPixels = false;
    auto c = previewScene(rib, unfiltered);
    REQUIRE(c.errors == 0);
    auto rmse = [&](const PreviewResult& r) {
        double s2 = 0, level = 0;
        for (int y = 0; y < 128; ++y)
            for (int x = 0; x < 128; ++x)
                for (int k = 0; k < 3; ++k) {
                    const double d = double(r.image.radiance[size_t(y) * 128 + size_t(x)][k]) -
                                     fb.pixel(x, y)[k];
                    s2 += d * d;
                    level += fb.pixel(x, y)[k];
                }
        return std::sqrt(s2 / (128.0 * 128.0 * 3)) / (level / (128.0 * 128.0 * 3));
    };
    const double filtered = rmse(p), sampled = rmse(c.frames.at(0));
    CAPTURE(filtered, sampled);
    CHECK(filtered < 0.85 * sampled);
    // Edge pixels (silhouettes, creases, shadow edges: a tenth of the mean between neighbours)
    // shaded at 3 x 3 points come nearer the final's 2 x 2 filtered samples than their one
    // sample at the centre (measured: 1.8% against 3.2%, 2,797 edge pixels).
    PreviewOptions centres;
    centres.edgeSamples = 1;
    auto d = previewScene(rib, centres);
    REQUIRE(d.errors == 0);
    const double oneSample = rmse(d.frames.at(0));
    CAPTURE(oneSample, p.edgePixels);
    CHECK(d.frames.at(0).edgePixels == 0);
    CHECK(p.edgePixels > 128);
    CHECK(p.edgePixels < 128 * 128 / 4);
    CHECK(filtered < 0.85 * oneSample);
    Previewed single;
    single.errors = reyes::test::parseFrames(
        rib,
        [&](FrameScene& frame, Diagnostics& diag) {
            RenderSettings s;
            s.threads = 1;
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
            single.frames.push_back(renderPreview(frame, diag, s, shaded));
        },
        single.diagnostics);
    REQUIRE(single.errors == 0);
    CHECK(single.frames.at(0).image.radiance == p.image.radiance);
}
