// GPU hemisphere sampling (book §5.3.1): the radiance mesh drawn from each record's position
// onto its sampling plane, many records per read-back, each in its own tile of one target.
#include <algorithm>
#include <cstdio>

#include "preview/gl_context.h"
#include "preview/plane_sampler.h"

namespace preview {

namespace {

const char* kVertex = R"(#version 430 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 radiance;
uniform vec3 origin, axisT, axisB, axisN;
uniform float nearPlane, farPlane;
out vec3 vRadiance;
out vec3 vLocal;
void main() {
    vec3 d = position - origin;
    vec3 l = vec3(dot(d, axisT), dot(d, axisB), dot(d, axisN));
    vLocal = l;
    vRadiance = radiance;
    // The plane at distance 1 spans [-2, 2]^2 (fov 126.87 degrees): x_ndc = x / (2 z).
    float A = (farPlane + nearPlane) / (farPlane - nearPlane);
    float B = -2.0 * farPlane * nearPlane / (farPlane - nearPlane);
    gl_Position = vec4(0.5 * l.x, 0.5 * l.y, A * l.z + B, l.z);
}
)";

const char* kFragment = R"(#version 430 core
in vec3 vRadiance;
in vec3 vLocal;
out vec4 result;
void main() { result = vec4(vRadiance, length(vLocal)); }
)";

class GlPlaneRendererImpl final : public GlPlaneRenderer {
  public:
    explicit GlPlaneRendererImpl(int n) : n_(n) {}
    bool init(std::string* why) {
        context_ = GlContext::create(why);
        if (!context_) return false;
        if (!gl_.create(kVertex, kFragment, why)) return false;
        size_ = n_ * kTiles;
        glBindTexture(GL_TEXTURE_2D, gl_.colour);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, size_, size_, 0, GL_RGBA, GL_FLOAT, nullptr);
        glBindRenderbuffer(GL_RENDERBUFFER, gl_.depth);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, size_, size_);
        glBindFramebuffer(GL_FRAMEBUFFER, gl_.fbo);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl_.colour, 0);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, gl_.depth);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
            if (why) *why = "the hemisphere target (RGBA32F + depth) is incomplete";
            return false;
        }
        return glGetError() == GL_NO_ERROR;
    }
    ~GlPlaneRendererImpl() override {
        if (!context_) return;
        context_->makeCurrent();
        gl_.destroy();
    }

    void setMesh(const RadianceMesh& mesh, const Vec3& background) override {
        context_->makeCurrent();
        background_ = background;
        indices_ = GLsizei(mesh.triangles.size());
        glBindVertexArray(gl_.vao);
        glBindBuffer(GL_ARRAY_BUFFER, gl_.buffers[0]);
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(mesh.P.size() * sizeof(Vec3)), mesh.P.data(), GL_STATIC_DRAW);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
        glEnableVertexAttribArray(0);
        glBindBuffer(GL_ARRAY_BUFFER, gl_.buffers[1]);
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(mesh.L.size() * sizeof(Vec3)), mesh.L.data(), GL_STATIC_DRAW);
        glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
        glEnableVertexAttribArray(1);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gl_.buffers[2]);
        glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.triangles.size() * sizeof(uint32_t)),
                     mesh.triangles.data(), GL_STATIC_DRAW);
        // The far plane beyond everything seen from anywhere inside the mesh's bound.
        Vec3 lo(1e30f), hi(-1e30f);
        for (const Vec3& p : mesh.P) {
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
        far_ = mesh.P.empty() ? 1.0f : 2.0f * glm::length(hi - lo) + 1.0f;
    }

    void render(const std::vector<Vec3>& P, const std::vector<Vec3>& N, const std::vector<float>& near,
                std::vector<Vec4>& pixels) override {
        context_->makeCurrent();
        const size_t per = size_t(n_) * size_t(n_);
        pixels.assign(P.size() * per, Vec4(0.0f));
        glBindFramebuffer(GL_FRAMEBUFFER, gl_.fbo);
        glUseProgram(gl_.program);
        glBindVertexArray(gl_.vao);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);
        glDisable(GL_CULL_FACE);
        glDisable(GL_BLEND);
        glEnable(GL_SCISSOR_TEST);
        const GLint origin = glGetUniformLocation(gl_.program, "origin"), t = glGetUniformLocation(gl_.program, "axisT"),
                    b = glGetUniformLocation(gl_.program, "axisB"), n = glGetUniformLocation(gl_.program, "axisN");
        const GLint nearPlane = glGetUniformLocation(gl_.program, "nearPlane");
        glUniform1f(glGetUniformLocation(gl_.program, "farPlane"), far_);
        std::vector<Vec4> target(size_t(size_) * size_t(size_));
        const size_t batch = size_t(kTiles) * size_t(kTiles);
        for (size_t first = 0; first < P.size(); first += batch) {
            const size_t count = std::min(batch, P.size() - first);
            for (size_t r = 0; r < count; ++r) {
                const int tx = int(r % kTiles) * n_, ty = int(r / kTiles) * n_;
                glViewport(tx, ty, n_, n_);
                glScissor(tx, ty, n_, n_);
                const float clearColour[4] = {background_.x, background_.y, background_.z, 0.0f};
                glClearBufferfv(GL_COLOR, 0, clearColour);
                glClearBufferfi(GL_DEPTH_STENCIL, 0, 1.0f, 0);
                const icache::Frame f = icache::Frame::around(N[first + r]);
                const Vec3& o = P[first + r];
                glUniform3f(origin, o.x, o.y, o.z);
                glUniform3f(t, f.t.x, f.t.y, f.t.z);
                glUniform3f(b, f.b.x, f.b.y, f.b.z);
                glUniform3f(n, f.n.x, f.n.y, f.n.z);
                const float d = near.empty() ? 1e-6f : near[std::min(first + r, near.size() - 1)];
                glUniform1f(nearPlane, std::max(d, 1e-6f));
                glDrawElements(GL_TRIANGLES, indices_, GL_UNSIGNED_INT, nullptr);
            }
            glReadBuffer(GL_COLOR_ATTACHMENT0);
            glPixelStorei(GL_PACK_ALIGNMENT, 4);
            glReadPixels(0, 0, size_, size_, GL_RGBA, GL_FLOAT, target.data());
            for (size_t r = 0; r < count; ++r) {
                const int tx = int(r % kTiles) * n_, ty = int(r / kTiles) * n_;
                Vec4* out = &pixels[(first + r) * per];
                for (int k = 0; k < n_; ++k)
                    std::copy_n(&target[size_t(ty + k) * size_t(size_) + size_t(tx)], n_, out + size_t(k) * size_t(n_));
            }
        }
        glDisable(GL_SCISSOR_TEST);
        glDisable(GL_DEPTH_TEST);
    }

  private:
    static constexpr int kTiles = 16;
    int n_, size_ = 0;
    std::unique_ptr<GlContext> context_;
    GlMeshPass gl_;
    GLsizei indices_ = 0;
    Vec3 background_{0.0f};
    float far_ = 1;
};

}  // namespace

std::unique_ptr<GlPlaneRenderer> GlPlaneRenderer::create(int resolution, std::string* why) {
    auto r = std::make_unique<GlPlaneRendererImpl>(std::clamp(resolution, 4, 256));
    if (!r->init(why)) return nullptr;
    return r;
}

}  // namespace preview
