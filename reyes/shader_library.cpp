#include "reyes/shader_library.h"

#include <cctype>
#include <filesystem>

#include "reyes/search_path.h"
#include "reyes/shader_layers.h"

namespace reyes {

namespace fs = std::filesystem;

namespace {

// RISpec 3.2's defaultsurface, for when even the shipped library cannot be read.
const char* kDefaultSurface = R"(
surface defaultsurface(float Kd = .8, Ka = .2) {
    float d = normalize(I) . normalize(N);
    Ci = Os * Cs * (Ka + Kd * d * d);
    Oi = Os;
})";

}  // namespace

ShaderLibrary::ShaderLibrary(std::string searchPath, Diagnostics& diag)
    : searchPath_(std::move(searchPath)), diag_(diag) {}

std::string ShaderLibrary::shippedFolder() {
    std::error_code ec;
    fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        fs::path installed = exe.parent_path().parent_path() / "share" / "reyes" / "shaders";
        if (fs::is_directory(installed, ec)) return installed.string();
    }
    return REYES_SHADER_SOURCE_DIR;
}

std::string ShaderLibrary::find(const std::string& name, const SourceLoc& loc) const {
    std::error_code ec;
    std::string file = name.size() > 3 && name.compare(name.size() - 3, 3, ".sl") == 0
                           ? name
                           : name + ".sl";
    if (file.find('/') != std::string::npos)
        return fs::is_regular_file(file, ec) ? file : std::string();
    const std::vector<std::string> folders = searchFolders(searchPath_, loc, shippedFolder());
    for (const std::string& d : folders) {
        fs::path candidate = fs::path(d) / file;
        if (fs::is_regular_file(candidate, ec)) return candidate.string();
    }
    // Scenes written on case-blind file systems name "RCglow" for RCGlow.sl: the same name
    // but for case, if exactly one folder's file matches (compiled() warns).
    auto lower = [](std::string s) {
        for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
        return s;
    };
    const std::string wanted = lower(file);
    for (const std::string& d : folders)
        for (const auto& entry : fs::directory_iterator(d, ec))
            if (entry.is_regular_file(ec) && lower(entry.path().filename().string()) == wanted)
                return entry.path().string();
    return {};
}

std::shared_ptr<const CompiledShader> ShaderLibrary::compiled(const std::string& name,
                                                              const SourceLoc& loc) {
    std::lock_guard lock(mutex_);
    auto it = cache_.find(name);
    if (it != cache_.end()) return it->second;
    std::shared_ptr<const CompiledShader> result;
    std::string path = find(name, loc);
    if (path.empty()) {
        diag_.report(ErrorCode::NoShader, Severity::Error, loc,
                     "shader \"" + name + "\" not found on the shader search path \"" +
                         searchPath_ + "\"");
    } else {
        if (fs::path(path).stem().string() != fs::path(name).stem().string())
            diag_.report(ErrorCode::NoShader, Severity::Warning, loc,
                         "shader \"" + name + "\" found as " + path + " (its name differs in case)");
        SlCompileOptions options;
        // #include: the shader's folder, then the shader search path (where collections keep
        // their headers), the shipped library last.
        options.includePath.push_back(fs::path(path).parent_path().string());
        for (const std::string& d : searchFolders(searchPath_, loc, shippedFolder()))
            options.includePath.push_back(d);
        options.includePath.push_back(shippedFolder());
        // The compiler reports to the render's diagnostics: "file.sl:LINE:COL: error: ...".
        result = compileShaderFile(path, options, diag_);
        if (!result)
            diag_.report(ErrorCode::NoShader, Severity::Warning, loc,
                         "shader \"" + name + "\" does not compile; left out");
    }
    cache_[name] = result;
    return result;
}

std::vector<ShaderArgument> ShaderLibrary::arguments(const ParamList& params) {
    std::vector<ShaderArgument> out;
    for (const Param& p : params) {
        ShaderArgument a;
        a.name = p.name;
        a.floats = p.floats;
        for (int i : p.ints) a.floats.push_back(float(i));
        a.strings = p.strings;
        out.push_back(std::move(a));
    }
    return out;
}

// What binding said of the RIB parameters (unknown names, wrong sizes), at the RIB request.
void ShaderLibrary::reportBinding(const Diagnostics& sd, const ShaderBinding& b) {
    for (const Diagnostic& d : sd.kept())
        diag_.report(ErrorCode::BadToken, Severity::Warning, b.loc, d.message);
}

std::shared_ptr<const Shader> ShaderLibrary::defaultSurface() {
    std::lock_guard lock(mutex_);
    if (!default_) {
        Diagnostics sd{Collect{}};
        auto c = compileShaderSource(kDefaultSurface, "<defaultsurface>", {}, sd);
        default_ = bindShader(c, {});
    }
    return default_;
}

std::shared_ptr<const Shader> ShaderLibrary::shader(const ShaderBinding& b,
                                                    const std::string& wantType,
                                                    const Mat4& shaderToCamera) {
    // "null" (RISpec Appendix A) names no shader of any type: Displacement "null" and
    // Atmosphere "null" clear what was set; the surface "null" is the shipped null.sl.
    if (!b.layers.empty()) {
        // A shader group: each layer bound on its own, in its own coordinate system.
        std::vector<BoundLayer> layers;
        for (const auto& l : b.layers) {
            BoundLayer bl;
            bl.handle = l.handle;
            const ShaderBinding& lb = *l.binding;
            auto c = compiled(lb.name, lb.loc);
            if (c && shaderType(*c) != wantType) {
                diag_.report(ErrorCode::NoShader, Severity::Error, lb.loc,
                             "\"" + lb.name + "\" is a " + shaderType(*c) + " shader, not a " +
                                 wantType + " shader");
                c = nullptr;
            }
            if (c) {
                Diagnostics sd{Collect{}};
                // Layers are declared together: the group's shader space is theirs.
                bl.shader = bindShader(c, arguments(lb.params), &sd, &shaderToCamera);
                reportBinding(sd, lb);
            }
            layers.push_back(std::move(bl));
        }
        return makeLayeredShader(std::move(layers), b.connections);
    }
    if (b.name == "null" && wantType != "surface") return nullptr;
    auto c = compiled(b.name, b.loc);
    if (c && shaderType(*c) != wantType) {
        diag_.report(ErrorCode::NoShader, Severity::Error, b.loc,
                     "\"" + b.name + "\" is a " + shaderType(*c) + " shader, not a " + wantType +
                         " shader");
        c = nullptr;
    }
    if (!c) return wantType == "surface" ? defaultSurface() : nullptr;
    Diagnostics sd{Collect{}};
    auto bound = bindShader(c, arguments(b.params), &sd, &shaderToCamera);
    reportBinding(sd, b);
    return bound;
}

std::shared_ptr<const LightShader> ShaderLibrary::light(const ShaderBinding& b,
                                                        const Mat4& shaderToCamera) {
    if (b.name == "null") return nullptr;
    auto c = compiled(b.name, b.loc);
    if (c && shaderType(*c) != "light") {
        diag_.report(ErrorCode::NoShader, Severity::Error, b.loc,
                     "\"" + b.name + "\" is a " + shaderType(*c) + " shader, not a light shader");
        c = nullptr;
    }
    if (!c) return nullptr;
    Diagnostics sd{Collect{}};
    auto bound = bindLightShader(c, arguments(b.params), &sd, &shaderToCamera);
    reportBinding(sd, b);
    return bound;
}

}  // namespace reyes
