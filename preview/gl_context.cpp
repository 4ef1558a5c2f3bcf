#include "preview/gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <vector>

namespace preview {

namespace {

const char* eglErrorName(EGLint e) {
    switch (e) {
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return "EGL error";
    }
}

bool hasExtension(const char* list, const char* name) {
    if (!list) return false;
    const size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)); p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == 0)) return true;
    return false;
}

// Displays to try, best first: a vendor GPU through EGL_EXT_device_enumeration (the NVIDIA
// driver has no surfaceless platform), then Mesa's surfaceless platform.
std::vector<EGLDisplay> candidateDisplays() {
    std::vector<EGLDisplay> out;
    const char* clientExt = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    auto getPlatformDisplay =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!getPlatformDisplay) return out;
    if (hasExtension(clientExt, "EGL_EXT_platform_device")) {
        auto queryDevices =
            reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
        auto queryDeviceString = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
            eglGetProcAddress("eglQueryDeviceStringEXT"));
        EGLDeviceEXT devices[16];
        EGLint count = 0;
        if (queryDevices && queryDevices(16, devices, &count))
            for (EGLint i = 0; i < count; ++i) {
                // Mesa's software device comes last, through the surfaceless platform.
                const char* ext = queryDeviceString ? queryDeviceString(devices[i], EGL_EXTENSIONS) : nullptr;
                if (hasExtension(ext, "EGL_MESA_device_software")) continue;
                EGLDisplay d = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
                if (d != EGL_NO_DISPLAY) out.push_back(d);
            }
    }
    if (hasExtension(clientExt, "EGL_MESA_platform_surfaceless")) {
        EGLDisplay d = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (d != EGL_NO_DISPLAY) out.push_back(d);
    }
    return out;
}

}  // namespace

std::unique_ptr<GlContext> GlContext::create(std::string* why) {
    std::string reasons;
    for (EGLDisplay display : candidateDisplays()) {
        EGLint major = 0, minor = 0;
        if (!eglInitialize(display, &major, &minor)) {
            reasons += std::string("eglInitialize: ") + eglErrorName(eglGetError()) + "; ";
            continue;
        }
        if (!eglBindAPI(EGL_OPENGL_API)) {
            reasons += "no desktop OpenGL API; ";
            eglTerminate(display);
            continue;
        }
        const EGLint configAttribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
        EGLConfig config = nullptr;
        EGLint configs = 0;
        eglChooseConfig(display, configAttribs, &config, 1, &configs);
        EGLContext context = EGL_NO_CONTEXT;
        // 4.5 first (DSA), 4.3 the least the splatter needs (SSBOs in the vertex shader).
        for (int wantMinor : {5, 3}) {
            const EGLint contextAttribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, wantMinor,
                                             EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                             EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
            context = eglCreateContext(display, configs > 0 ? config : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT,
                                       contextAttribs);
            if (context != EGL_NO_CONTEXT) break;
        }
        if (context == EGL_NO_CONTEXT) {
            reasons += std::string("no OpenGL 4.3 core context: ") + eglErrorName(eglGetError()) + "; ";
            eglTerminate(display);
            continue;
        }
        if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
            reasons += std::string("eglMakeCurrent: ") + eglErrorName(eglGetError()) + "; ";
            eglDestroyContext(display, context);
            eglTerminate(display);
            continue;
        }
        std::unique_ptr<GlContext> gl(new GlContext());
        gl->display_ = display;
        gl->context_ = context;
        const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
        const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
        gl->renderer_ = std::string(renderer ? renderer : "?") + ", OpenGL " + (version ? version : "?");
        return gl;
    }
    if (why) *why = reasons.empty() ? "no EGL display (no EGL_MESA_platform_surfaceless or device platform)" : reasons;
    return nullptr;
}

GlContext::~GlContext() {
    if (!display_) return;
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_) eglDestroyContext(display_, context_);
    // The display stays initialised: other contexts of this process may share it.
}

bool GlContext::makeCurrent() {
    return eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) == EGL_TRUE;
}

namespace {
GLuint compile(GLenum type, const char* source, std::string* error) {
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &source, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[4096];
        glGetShaderInfoLog(s, sizeof log, nullptr, log);
        if (error) *error = log;
        glDeleteShader(s);
        return 0;
    }
    return s;
}
}  // namespace

GLuint linkProgram(const char* vertex, const char* fragment, std::string* error) {
    GLuint program = glCreateProgram();
    GLuint shaders[2] = {0, 0};
    if (fragment) {
        shaders[0] = compile(GL_VERTEX_SHADER, vertex, error);
        shaders[1] = compile(GL_FRAGMENT_SHADER, fragment, error);
        if (!shaders[0] || !shaders[1]) return 0;
    } else {
        shaders[0] = compile(GL_COMPUTE_SHADER, vertex, error);
        if (!shaders[0]) return 0;
    }
    for (GLuint s : shaders)
        if (s) glAttachShader(program, s);
    glLinkProgram(program);
    for (GLuint s : shaders)
        if (s) glDeleteShader(s);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[4096];
        glGetProgramInfoLog(program, sizeof log, nullptr, log);
        if (error) *error = log;
        glDeleteProgram(program);
        return 0;
    }
    return program;
}

}  // namespace preview

namespace preview {

bool GlMeshPass::create(const char* vertex, const char* fragment, std::string* why) {
    program = linkProgram(vertex, fragment, why);
    if (!program) return false;
    glGenVertexArrays(1, &vao);
    glGenBuffers(3, buffers);
    glGenTextures(1, &colour);
    glGenRenderbuffers(1, &depth);
    glGenFramebuffers(1, &fbo);
    return true;
}

void GlMeshPass::destroy() {
    glDeleteFramebuffers(1, &fbo);
    glDeleteRenderbuffers(1, &depth);
    glDeleteTextures(1, &colour);
    glDeleteBuffers(3, buffers);
    glDeleteVertexArrays(1, &vao);
    if (program) glDeleteProgram(program);
    *this = GlMeshPass{};
}

}  // namespace preview
