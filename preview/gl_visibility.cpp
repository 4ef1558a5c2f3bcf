#include <algorithm>

#include "preview/gl_context.h"
#include "preview/visibility.h"

namespace preview {

namespace {

// Camera space to clip space in RenderMan's raster convention: ndc x = 2 raster x / W - 1, ndc
// y = 2 raster y / H - 1 (raster row y is GL row y, so the read-back rows are raster rows).
const char* kVertex = R"(#version 430 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec2 corner;   // barycentrics of the triangle's corner
layout(location = 2) in uvec2 ids;     // mesh, triangle
uniform mat4 worldToCamera;
uniform int perspective;
uniform vec4 scale;  // a_x, b_x, a_y, b_y
uniform vec2 depth;  // A, B: clip z = A z + B
out vec2 vBary;
flat out uvec2 vIds;
void main() {
    vec3 c = (worldToCamera * vec4(position, 1.0)).xyz;
    vBary = corner;
    vIds = ids;
    float w = perspective != 0 ? c.z : 1.0;
    gl_Position = vec4(scale.x * c.x + scale.y * w, scale.z * c.y + scale.w * w, depth.x * c.z + depth.y, w);
}
)";

const char* kFragment = R"(#version 430 core
in vec2 vBary;
flat in uvec2 vIds;
out vec4 result;
void main() { result = vec4(float(vIds.x + 1u), float(vIds.y + 1u), vBary); }
)";

class GlVisibilityImpl final : public GlVisibility {
  public:
    bool init(std::string* why) {
        context_ = GlContext::create(why);
        if (!context_) return false;
        if (!gl_.create(kVertex, kFragment, why)) return false;
        return glGetError() == GL_NO_ERROR;
    }
    ~GlVisibilityImpl() override {
        if (!context_) return;
        context_->makeCurrent();
        gl_.destroy();
    }
    std::string name() const override { return "OpenGL: " + context_->renderer(); }

    void setTriangles(const TriangleSoup& soup) override {
        context_->makeCurrent();
        const size_t n = soup.mesh.size();
        vertices_ = GLsizei(std::min(soup.P.size(), 3 * n));
        std::vector<glm::vec2> corners(static_cast<size_t>(vertices_));
        std::vector<glm::uvec2> ids(static_cast<size_t>(vertices_));
        for (size_t v = 0; v < size_t(vertices_); ++v) {
            corners[v] = v % 3 == 1 ? glm::vec2(1, 0) : v % 3 == 2 ? glm::vec2(0, 1) : glm::vec2(0, 0);
            ids[v] = glm::uvec2(soup.mesh[v / 3], soup.triangle[v / 3]);
        }
        glBindVertexArray(gl_.vao);
        glBindBuffer(GL_ARRAY_BUFFER, gl_.buffers[0]);
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(size_t(vertices_) * sizeof(Vec3)), soup.P.data(), GL_STATIC_DRAW);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
        glEnableVertexAttribArray(0);
        glBindBuffer(GL_ARRAY_BUFFER, gl_.buffers[1]);
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(corners.size() * sizeof(glm::vec2)), corners.data(), GL_STATIC_DRAW);
        glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
        glEnableVertexAttribArray(1);
        glBindBuffer(GL_ARRAY_BUFFER, gl_.buffers[2]);
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(ids.size() * sizeof(glm::uvec2)), ids.data(), GL_STATIC_DRAW);
        glVertexAttribIPointer(2, 2, GL_UNSIGNED_INT, 0, nullptr);
        glEnableVertexAttribArray(2);
    }

    void render(const View& v, float far, std::vector<VisibleTriangle>& out) override {
        context_->makeCurrent();
        if (v.width != width_ || v.height != height_) {
            width_ = v.width;
            height_ = v.height;
            glBindTexture(GL_TEXTURE_2D, gl_.colour);
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, width_, height_, 0, GL_RGBA, GL_FLOAT, nullptr);
            glBindRenderbuffer(GL_RENDERBUFFER, gl_.depth);
            glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, width_, height_);
            glBindFramebuffer(GL_FRAMEBUFFER, gl_.fbo);
            glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl_.colour, 0);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, gl_.depth);
        }
        out.assign(size_t(width_) * size_t(height_), VisibleTriangle{});
        glBindFramebuffer(GL_FRAMEBUFFER, gl_.fbo);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) return;
        glViewport(0, 0, width_, height_);
        const float zero[4] = {0, 0, 0, 0};
        glClearBufferfv(GL_COLOR, 0, zero);
        glClearBufferfi(GL_DEPTH_STENCIL, 0, 1.0f, 0);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);
        glDisable(GL_CULL_FACE);
        glDisable(GL_BLEND);
        glUseProgram(gl_.program);
        const float* s = v.screen;
        const float focal = v.perspective ? v.focal : 1.0f;
        glUniformMatrix4fv(glGetUniformLocation(gl_.program, "worldToCamera"), 1, GL_FALSE, &v.worldToCamera[0][0]);
        glUniform1i(glGetUniformLocation(gl_.program, "perspective"), v.perspective ? 1 : 0);
        glUniform4f(glGetUniformLocation(gl_.program, "scale"), 2 * focal / (s[1] - s[0]), -(s[1] + s[0]) / (s[1] - s[0]),
                    -2 * focal / (s[3] - s[2]), (s[3] + s[2]) / (s[3] - s[2]));
        // Depth from the near plane to `far` onto [-1, 1]: projective for a perspective camera
        // (clip z / w), linear for an orthographic one (w = 1).
        const float f = far, n = v.perspective ? std::max(v.hither, 1e-5f * far) : std::min(v.hither, 0.0f);
        if (v.perspective)
            glUniform2f(glGetUniformLocation(gl_.program, "depth"), (f + n) / (f - n), -2 * f * n / (f - n));
        else
            glUniform2f(glGetUniformLocation(gl_.program, "depth"), 2 / (f - n), -(f + n) / (f - n));
        glBindVertexArray(gl_.vao);
        glDrawArrays(GL_TRIANGLES, 0, vertices_);
        glDisable(GL_DEPTH_TEST);
        std::vector<Vec4> px(out.size());
        glReadBuffer(GL_COLOR_ATTACHMENT0);
        glPixelStorei(GL_PACK_ALIGNMENT, 4);
        glReadPixels(0, 0, width_, height_, GL_RGBA, GL_FLOAT, px.data());
        for (size_t i = 0; i < px.size(); ++i)
            if (px[i].x > 0) out[i] = VisibleTriangle{uint32_t(px[i].x) - 1, uint32_t(px[i].y) - 1, px[i].z, px[i].w};
    }

  private:
    std::unique_ptr<GlContext> context_;
    GlMeshPass gl_;
    GLsizei vertices_ = 0;
    int width_ = 0, height_ = 0;
};

}  // namespace

std::unique_ptr<GlVisibility> GlVisibility::create(std::string* why) {
    auto v = std::make_unique<GlVisibilityImpl>();
    if (!v->init(why)) return nullptr;
    return v;
}

}  // namespace preview
