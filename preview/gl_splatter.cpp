// Irradiance splatting on the GPU (book §5.1): one instanced quad per record over the raster
// rectangle of its validity sphere (Algorithm 15, computed in the vertex shader from the
// record), a fragment shader that weighs the G-buffer point under each pixel (Algorithm 16)
// and additive float blending of (w E, w) into an RGBA32F target.
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "preview/gl_context.h"
#include "preview/preview.h"
#include "util/diagnostics.h"

namespace preview {

namespace {

// One record as the shaders read it (std430: vec4 aligned): P.w = R.
struct GpuRecord {
    float P[4], N[4], E[4], rot[3][4], trans[3][4];
};

const char* kVertex = R"(#version 430 core
struct Record { vec4 P; vec4 N; vec4 E; vec4 rot[3]; vec4 trans[3]; };
layout(std430, binding = 0) readonly buffer Records { Record records[]; };
uniform mat4 worldToCamera;
uniform float cameraScale;
uniform int perspective;
uniform float focal;
uniform vec4 screen;  // left right bottom top
uniform vec2 size;
uniform float hither;
uniform float reach;  // validity radius per unit R
flat out int recordIndex;

vec2 toRaster(vec3 c) {
    vec2 xy = c.xy;
    if (perspective != 0) xy *= focal / c.z;
    return vec2((xy.x - screen.x) * size.x / (screen.y - screen.x),
                (screen.w - xy.y) * size.y / (screen.w - screen.z));
}

void main() {
    recordIndex = gl_InstanceID;
    Record r = records[gl_InstanceID];
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
    gl_Position = vec4(2.0, 2.0, 0.0, 1.0);  // culled unless a rectangle is found
    float R = r.P.w;
    if (!(R > 0.0)) return;
    vec3 c = (worldToCamera * vec4(r.P.xyz, 1.0)).xyz;
    float rad = reach * R * cameraScale;
    vec4 rect;
    if (perspective != 0 && c.z + rad <= hither) return;
    if (perspective != 0 && c.z - rad <= hither) {
        rect = vec4(0.0, 0.0, size);
    } else {
        vec2 lo = vec2(1e30), hi = vec2(-1e30);
        for (int k = 0; k < 8; ++k) {
            vec3 q = c + vec3((k & 1) != 0 ? rad : -rad, (k & 2) != 0 ? rad : -rad,
                              (k & 4) != 0 ? rad : -rad);
            vec2 p = toRaster(q);
            lo = min(lo, p);
            hi = max(hi, p);
        }
        if (!(hi.x >= 0.0 && hi.y >= 0.0 && lo.x <= size.x && lo.y <= size.y)) return;
        rect = vec4(floor(max(lo, vec2(0.0))), ceil(min(hi, size)));
    }
    vec2 px = mix(rect.xy, rect.zw, corner);
    // Raster row y is GL row y: the G-buffer and the read-back rows stay in raster order.
    gl_Position = vec4(px / size * 2.0 - 1.0, 0.0, 1.0);
}
)";

const char* kFragment = R"(#version 430 core
struct Record { vec4 P; vec4 N; vec4 E; vec4 rot[3]; vec4 trans[3]; };
layout(std430, binding = 0) readonly buffer Records { Record records[]; };
layout(binding = 0) uniform sampler2D gPosition;  // xyz, w = 1 where something is seen
layout(binding = 1) uniform sampler2D gNormal;
uniform int weighting;  // 0 Ward (eq. 2.8), 1 Tabellion (eq. 2.11)
uniform float accuracy;
uniform float inFrontTolerance;
uniform int useGradients;
flat in int recordIndex;
out vec4 result;

void main() {
    ivec2 pix = ivec2(gl_FragCoord.xy);
    vec4 p4 = texelFetch(gPosition, pix, 0);
    if (p4.w == 0.0) discard;
    vec3 p = p4.xyz, n = texelFetch(gNormal, pix, 0).xyz;
    Record r = records[recordIndex];
    float R = r.P.w;
    vec3 pi = r.P.xyz, ni = r.N.xyz;
    float dist = length(p - pi);
    float normalTerm = sqrt(max(0.0, 1.0 - dot(n, ni)));
    float w;
    if (weighting == 0) {
        float err = dist / R + normalTerm;
        w = err > 0.0 ? max(0.0, 1.0 / err - 1.0 / accuracy) : 1e10;
    } else {
        // 1 / sqrt(1 - cos 10 degrees)
        float ep = dist / (0.5 * R), en = normalTerm * 8.2055097;
        w = max(0.0, 1.0 - accuracy * max(ep, en));
    }
    if (!(w > 0.0)) discard;
    // eq. 2.10: not in front of p
    if (dot(p - pi, 0.5 * (n + ni)) < -inFrontTolerance * R) discard;
    vec3 E = r.E.xyz;
    if (useGradients != 0) {
        // eq. 2.7
        vec3 axis = cross(ni, n), offset = p - pi;
        E += vec3(dot(axis, r.rot[0].xyz) + dot(offset, r.trans[0].xyz),
                  dot(axis, r.rot[1].xyz) + dot(offset, r.trans[1].xyz),
                  dot(axis, r.rot[2].xyz) + dot(offset, r.trans[2].xyz));
        E = max(E, vec3(0.0));
    }
    result = vec4(w * E, w);
}
)";

void put(float* out, const glm::vec3& v, float w) {
    out[0] = v.x;
    out[1] = v.y;
    out[2] = v.z;
    out[3] = w;
}

class GlSplatter final : public Splatter {
  public:
    bool init(std::string* why) {
        context_ = GlContext::create(why);
        if (!context_) return false;
        program_ = linkProgram(kVertex, kFragment, why);
        if (!program_) {
            if (why) *why = "splatting shaders: " + *why;
            return false;
        }
        glGenVertexArrays(1, &vao_);
        glGenBuffers(1, &records_);
        glGenTextures(3, textures_);
        glGenFramebuffers(1, &fbo_);
        return glGetError() == GL_NO_ERROR;
    }
    ~GlSplatter() override {
        if (!context_) return;
        context_->makeCurrent();
        glDeleteFramebuffers(1, &fbo_);
        glDeleteTextures(3, textures_);
        glDeleteBuffers(1, &records_);
        glDeleteVertexArrays(1, &vao_);
        if (program_) glDeleteProgram(program_);
    }
    std::string name() const override { return "OpenGL: " + context_->renderer(); }

    void setGBuffer(const GBuffer& g) override {
        context_->makeCurrent();
        view_ = g.view;
        const int w = g.view.width, h = g.view.height;
        std::vector<float> position(g.size() * 4), normal(g.size() * 4);
        for (size_t i = 0; i < g.size(); ++i) {
            put(&position[4 * i], g.P[i], g.valid[i] ? 1.0f : 0.0f);
            put(&normal[4 * i], g.N[i], 0.0f);
        }
        auto upload = [&](GLuint tex, const float* data) {
            glBindTexture(GL_TEXTURE_2D, tex);
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, data);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        };
        upload(textures_[0], position.data());
        upload(textures_[1], normal.data());
        upload(textures_[2], nullptr);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, textures_[2], 0);
        complete_ = glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
        if (!complete_)
            reyes::runtimeWarning(reyes::SourceLoc{},
                                  "preview: the RGBA32F splat buffer is incomplete");
        clear();
    }

    void clear() override {
        context_->makeCurrent();
        glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
        const float zero[4] = {0, 0, 0, 0};
        glClearBufferfv(GL_COLOR, 0, zero);
    }

    void splat(const icache::Cache& cache, size_t first, size_t count, const SplatSettings& s) override {
        context_->makeCurrent();
        const size_t end = std::min(first + count, cache.size());
        if (end <= first || !complete_) return;
        std::vector<GpuRecord> data(end - first);
        for (size_t k = first; k < end; ++k) {
            const icache::Record& r = cache.record(uint32_t(k));
            GpuRecord& g = data[k - first];
            put(g.P, r.P, r.R.load(std::memory_order_relaxed));
            put(g.N, r.N, 0);
            put(g.E, r.E, 0);
            for (int c = 0; c < 3; ++c) {
                put(g.rot[c], r.rotationGradient[c], 0);
                put(g.trans[c], r.translationGradient[c], 0);
            }
        }
        glBindBuffer(GL_SHADER_STORAGE_BUFFER, records_);
        glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(data.size() * sizeof(GpuRecord)), data.data(),
                     GL_STREAM_DRAW);
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, records_);

        glUseProgram(program_);
        const glm::mat3 m(view_.worldToCamera);
        const float scale = std::max({glm::length(m[0]), glm::length(m[1]), glm::length(m[2])});
        glUniformMatrix4fv(glGetUniformLocation(program_, "worldToCamera"), 1, GL_FALSE,
                           &view_.worldToCamera[0][0]);
        glUniform1f(glGetUniformLocation(program_, "cameraScale"), scale);
        glUniform1i(glGetUniformLocation(program_, "perspective"), view_.perspective ? 1 : 0);
        glUniform1f(glGetUniformLocation(program_, "focal"), view_.focal);
        glUniform4f(glGetUniformLocation(program_, "screen"), view_.screen[0], view_.screen[1],
                    view_.screen[2], view_.screen[3]);
        glUniform2f(glGetUniformLocation(program_, "size"), float(view_.width), float(view_.height));
        glUniform1f(glGetUniformLocation(program_, "hither"), view_.hither);
        glUniform1f(glGetUniformLocation(program_, "reach"), icache::validityRadius(s.weighting, s.accuracy, 1.0f));
        glUniform1i(glGetUniformLocation(program_, "weighting"), s.weighting == icache::Weighting::Ward ? 0 : 1);
        glUniform1f(glGetUniformLocation(program_, "accuracy"), s.accuracy);
        glUniform1f(glGetUniformLocation(program_, "inFrontTolerance"), s.inFrontTolerance);
        glUniform1i(glGetUniformLocation(program_, "useGradients"), s.useGradients ? 1 : 0);

        glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
        glViewport(0, 0, view_.width, view_.height);
        glDisable(GL_DEPTH_TEST);
        glDisable(GL_CULL_FACE);
        glEnable(GL_BLEND);
        glBlendEquation(GL_FUNC_ADD);
        glBlendFunc(GL_ONE, GL_ONE);
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, textures_[0]);
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_2D, textures_[1]);
        glBindVertexArray(vao_);
        glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, GLsizei(data.size()));
        glDisable(GL_BLEND);
    }

    void read(std::vector<Vec4>& sums) override {
        context_->makeCurrent();
        sums.assign(size_t(view_.width) * size_t(view_.height), Vec4(0.0f));
        if (!complete_) return;
        glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
        glReadBuffer(GL_COLOR_ATTACHMENT0);
        glPixelStorei(GL_PACK_ALIGNMENT, 4);
        glReadPixels(0, 0, view_.width, view_.height, GL_RGBA, GL_FLOAT, sums.data());
    }

  private:
    std::unique_ptr<GlContext> context_;
    GLuint program_ = 0, vao_ = 0, records_ = 0, fbo_ = 0;
    GLuint textures_[3] = {0, 0, 0};  // position, normal, splat buffer
    View view_;
    bool complete_ = false;
};

}  // namespace

std::unique_ptr<Splatter> makeGlSplatter(std::string* why) {
    auto s = std::make_unique<GlSplatter>();
    if (!s->init(why)) return nullptr;
    return s;
}

bool softwareRenderer(const std::string& name) {
    return name.find("llvmpipe") != std::string::npos || name.find("softpipe") != std::string::npos ||
           name.find("swrast") != std::string::npos;
}

bool gpuDevicePresent() {
    // Any entry of `folder` whose name starts with `prefix`.
    const auto any = [](const char* folder, const char* prefix) {
        std::error_code ec;
        for (const auto& entry : std::filesystem::directory_iterator(folder, ec))
            if (entry.path().filename().string().rfind(prefix, 0) == 0) return true;
        return false;
    };
    static const bool present = any("/dev/dri", "renderD") || any("/dev", "nvidia");
    return present;
}

std::unique_ptr<Splatter> makeSplatter(SplatterChoice choice) {
    if (choice == SplatterChoice::Cpu) return makeCpuSplatter();
    if (choice == SplatterChoice::Automatic && !gpuDevicePresent()) {
        reyes::runtimeWarningOnce("preview splatter", reyes::SourceLoc{},
                                  "preview: no GPU device here (/dev/dri/renderD*, /dev/nvidia*): "
                                  "splatting on the CPU");
        return makeCpuSplatter();
    }
    std::string why;
    if (auto gl = makeGlSplatter(&why)) {
        // A software rasteriser runs the same fragments several times slower than the CPU
        // splatter's loops (docs/preview.md): automatic choice takes the CPU then.
        if (choice == SplatterChoice::OpenGL || !softwareRenderer(gl->name())) return gl;
        reyes::runtimeWarningOnce(
            "preview splatter", reyes::SourceLoc{},
            "preview: OpenGL is software here (" + gl->name() + "): splatting on the CPU");
    } else {
        reyes::runtimeWarningOnce("preview splatter", reyes::SourceLoc{},
                                  "preview: no OpenGL context (" + why + "): splatting on the CPU");
    }
    return makeCpuSplatter();
}

}  // namespace preview
