// A headless OpenGL 4.3+ core context through EGL (no display, no window): Mesa's surfaceless
// platform (llvmpipe on machines without a GPU), else the EGL device platform (a vendor
// driver's GPU). One context per thread that makes it; the objects using it stay on that thread.
#pragma once

#include <memory>
#include <string>

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

namespace preview {

class GlContext {
  public:
    /// Null, with the reason in `why`, when no context can be made here.
    static std::unique_ptr<GlContext> create(std::string* why);
    ~GlContext();
    GlContext(const GlContext&) = delete;
    GlContext& operator=(const GlContext&) = delete;

    /// Makes it current on the calling thread.
    bool makeCurrent();
    /// GL_RENDERER and GL_VERSION.
    std::string renderer() const { return renderer_; }

  private:
    GlContext() = default;
    void* display_ = nullptr;
    void* context_ = nullptr;
    std::string renderer_;
};

/// Compiles and links a program from vertex + fragment (or a compute) shader source; 0 with
/// the log in `error`.
GLuint linkProgram(const char* vertex, const char* fragment, std::string* error);

/// The GL objects of a pass that draws a mesh into a colour + depth target of its own (the
/// visibility buffer, the hemisphere planes): named together, deleted together, each with
/// its context current.
struct GlMeshPass {
    GLuint program = 0, vao = 0, colour = 0, depth = 0, fbo = 0;
    GLuint buffers[3] = {0, 0, 0};
    /// Links the program and names the other objects; false with the reason.
    bool create(const char* vertex, const char* fragment, std::string* why);
    void destroy();
};

}  // namespace preview
