#include "reyes/procedural.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "reyes/procedural_program.h"
#include "reyes/scene.h"
#include "reyes/search_path.h"
#include "ribparse/ribparse.h"

namespace reyes {

namespace fs = std::filesystem;

namespace {

// A procedural before expansion: only its bound, until a bucket reaches it.
class ProceduralSurface : public Surface {
  public:
    ProceduralSurface(std::shared_ptr<ProceduralHost> host,
                      std::shared_ptr<const ProceduralCall> call)
        : host_(std::move(host)), call_(std::move(call)) {}
    Bound3 bound() const override { return call_->bound; }
    void tessellate(TessellationContext& ctx) const override {
        // The detail is the raster area of the bound (RISpec §5.7); unbounded when the bound
        // reaches behind the eye plane.
        const Bound3& b = call_->bound;
        Box2 box;
        bool behind = false;
        for (int c = 0; c < 8; ++c) {
            Vec3 p((c & 1) ? b.max.x : b.min.x, (c & 2) ? b.max.y : b.min.y,
                   (c & 4) ? b.max.z : b.min.z);
            Vec3 r = ctx.toRaster(p);
            if (r.z < ctx.hither()) behind = true;
            box.extend(Vec2(r));
        }
        float detail =
            behind ? 1e30f
                   : std::max(0.0f, box.max.x - box.min.x) * std::max(0.0f, box.max.y - box.min.y);
        ctx.push(host_->expand(*call_, host_, ctx.primitive(), detail));
    }

  private:
    std::shared_ptr<ProceduralHost> host_;
    std::shared_ptr<const ProceduralCall> call_;
};

class ProceduralFactory : public PrimitiveFactory {
  public:
    ProceduralFactory(std::shared_ptr<ProceduralHost> host, ProceduralCall call)
        : host_(std::move(host)), call_(std::make_shared<const ProceduralCall>(std::move(call))) {}
    void emit(std::vector<std::unique_ptr<Surface>>& out, const EmitContext&) const override {
        out.push_back(std::make_unique<ProceduralSurface>(host_, call_));
    }

  private:
    std::shared_ptr<ProceduralHost> host_;
    std::shared_ptr<const ProceduralCall> call_;
};

std::vector<std::string> splitWords(const std::string& command) {
    std::istringstream in(command);
    std::vector<std::string> words;
    for (std::string w; in >> w;) words.push_back(w);
    return words;
}

}  // namespace

std::shared_ptr<PrimitiveFactory> makeProcedural(std::shared_ptr<ProceduralHost> host,
                                                 ProceduralCall call) {
    return std::make_shared<ProceduralFactory>(std::move(host), std::move(call));
}

ProceduralHost::ProceduralHost(const SceneBuilder& world, Diagnostics& diag)
    : world_(world), diag_(diag) {}

// A DynamicLoad plug-in's entry points (RISpec 3.2 §5.7). Plug-ins stay loaded for the life
// of the process: the free functions of procedurals they made may run after the frame.
struct ProceduralHost::Plugin {
    void* (*convertParameters)(char* paramstr) = nullptr;
    void (*subdivide)(void* data, float detail) = nullptr;
    void (*free)(void* data) = nullptr;
};

ProceduralHost::~ProceduralHost() = default;

namespace {

// Plug-ins shipped with reyes: lib/reyes/procedurals beside the bin folder of the executable.
std::string shippedPlugins() {
    std::error_code ec;
    fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) return {};
    return (exe.parent_path().parent_path() / "lib" / "reyes" / "procedurals").string();
}

}  // namespace

std::string ProceduralHost::find(const std::string& name, const SourceLoc& loc,
                                 const std::vector<std::string>& suffixes) const {
    std::error_code ec;
    if (name.find('/') != std::string::npos) {
        for (const std::string& suffix : suffixes)
            if (fs::is_regular_file(name + suffix, ec)) return name + suffix;
        return {};
    }
    std::vector<std::string> dirs = searchFolders(world_.options().proceduralPath, loc);
    if (loc.file) {
        fs::path ribDir = fs::path(*loc.file).parent_path();
        dirs.push_back(ribDir.empty() ? std::string(".") : ribDir.string());
    }
    dirs.push_back(shippedPlugins());
    for (const std::string& d : dirs)
        for (const std::string& suffix : suffixes) {
            fs::path candidate = fs::path(d.empty() ? "." : d) / (name + suffix);
            if (fs::is_regular_file(candidate, ec)) return candidate.string();
        }
    return {};
}

ProceduralProgram* ProceduralHost::program(const std::string& command, const SourceLoc& loc) {
    for (auto& p : programs_)
        if (p.first == command) return p.second.get();
    std::vector<std::string> argv = splitWords(command);
    std::string why = "no program named";
    std::unique_ptr<ProceduralProgram> started;
    if (!argv.empty()) {
        // Bare names are looked for on the procedural search path, then beside the RIB file
        // that names them, then on $PATH.
        if (argv[0].find('/') == std::string::npos) {
            std::string found = find(argv[0], loc, {""});
            if (!found.empty()) argv[0] = found;
        }
        started = ProceduralProgram::start(argv, why);
    }
    if (!started)
        diag_.report(ErrorCode::NoFile, Severity::Error, loc,
                     "Procedural \"RunProgram\": cannot start \"" + command + "\": " + why);
    programs_.emplace_back(command, std::move(started));
    return programs_.back().second.get();
}

const ProceduralHost::Plugin* ProceduralHost::plugin(const std::string& name,
                                                     const SourceLoc& loc) {
    for (auto& p : plugins_)
        if (p.first == name) return p.second.get();
    std::unique_ptr<Plugin> loaded;
    std::string path = find(name, loc, {"", ".so"});
    std::string why;
    if (path.empty()) {
        why = "not found on the procedural search path, beside the RIB file or in " +
              shippedPlugins();
    } else {
        // dlopen looks names without a slash up on the library path: give it the path.
        if (path.find('/') == std::string::npos) path = "./" + path;
        void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) {
            const char* e = dlerror();
            why = e ? e : "dlopen failed";
        } else {
            loaded = std::make_unique<Plugin>();
            loaded->convertParameters =
                reinterpret_cast<void* (*)(char*)>(dlsym(handle, "ConvertParameters"));
            loaded->subdivide = reinterpret_cast<void (*)(void*, float)>(dlsym(handle, "Subdivide"));
            loaded->free = reinterpret_cast<void (*)(void*)>(dlsym(handle, "Free"));
            if (!loaded->convertParameters || !loaded->subdivide || !loaded->free) {
                why = path + " lacks ConvertParameters, Subdivide or Free";
                loaded.reset();
            }
        }
    }
    if (!loaded)
        diag_.report(ErrorCode::NoFile, Severity::Error, loc,
                     "Procedural \"DynamicLoad\": cannot load \"" + name + "\": " + why);
    plugins_.emplace_back(name, std::move(loaded));
    return plugins_.back().second.get();
}

std::vector<FramePrimitive> ProceduralHost::expand(const ProceduralCall& call,
                                                   const std::shared_ptr<ProceduralHost>& self,
                                                   const PrimitiveContext& parent, float detail) {
    if (parent.proceduralDepth >= kMaxDepth) {
        diag_.report(ErrorCode::Limit, Severity::Error, call.loc,
                     "Procedural \"" + call.kind + "\": nested more than " +
                         std::to_string(kMaxDepth) +
                         " procedurals deep (does it expand to itself?); left out");
        return {};
    }
    std::lock_guard lock(mutex_);
    SceneBuilder builder(diag_, nullptr);
    builder.beginProcedural(world_, parent, self);
    std::unique_ptr<RibParser> ownParser;
    RibParser* parser = parser_;
    if (!parser) {
        ownParser = std::make_unique<RibParser>(builder, diag_);
        parser = ownParser.get();
    }
    if (call.kind == "DelayedReadArchive") {
        parser->readArchive(call.args.at(0), builder, call.loc);
    } else if (call.kind == "RunProgram") {
        ProceduralProgram* p = program(call.args.at(0), call.loc);
        if (!p || p->broken()) return {};  // reported when it failed
        std::string why;
        auto reply = p->request(detail * world_.options().relativeDetail,
                                call.args.size() > 1 ? call.args[1] : "", why);
        if (!reply) {
            diag_.report(ErrorCode::System, Severity::Error, call.loc,
                         "Procedural \"RunProgram\" \"" + call.args[0] + "\": " + why);
            return {};
        }
        parser->readInWorld(std::move(reply), "RunProgram " + call.args[0], builder, call.loc);
        if (p->broken())
            diag_.report(ErrorCode::System, Severity::Error, call.loc,
                         "Procedural \"RunProgram\" \"" + call.args[0] +
                             "\": the program broke the pipe protocol; it is not asked again");
    } else if (call.kind == "DynamicLoad") {
        const Plugin* p = plugin(call.args.at(0), call.loc);
        if (!p) return {};  // reported when it failed
        // RISpec: the parameter string is converted, the data subdivided once, then freed.
        std::string params = call.args.size() > 1 ? call.args[1] : "";
        std::vector<char> paramstr(params.begin(), params.end());
        paramstr.push_back('\0');
        float d = detail * world_.options().relativeDetail;
        parser->callInWorld("DynamicLoad " + call.args[0], builder, call.loc, [&] {
            void* data = p->convertParameters(paramstr.data());
            p->subdivide(data, d);
            p->free(data);
        });
    } else if (call.function) {
        const ProceduralFunction& f = *call.function;
        float d = detail * world_.options().relativeDetail;
        parser->callInWorld("a plug-in's procedural", builder, call.loc,
                            [&] { f.subdivide(f.data, d); });
    }
    return builder.takePrimitives();
}

}  // namespace reyes
