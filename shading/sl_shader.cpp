// Compiled shaders bound to parameter values: the Shader and LightShader the renderer runs.
#include <atomic>
#include <cstdio>
#include <fstream>
#include <glm/gtc/matrix_inverse.hpp>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "shading/compiler.h"
#include "shading/shadeops.h"
#include "shading/shading.h"
#include "shading/sl_ast.h"
#include "shading/sl_parser.h"
#include "shading/sl_preprocessor.h"
#include "shading/sl_program.h"
#include "shading/vm.h"
#include "util/diagnostics.h"

namespace reyes {

struct CompiledShader {
    std::shared_ptr<const sl::Program> program;
    // What it was compiled from, to compile variants with parameters made varying.
    std::string source, name;
    SlCompileOptions options;

    /// The program with `names` (parameters) varying; null if that does not compile (a
    /// uniform use of one of them). Compiled once per set.
    std::shared_ptr<const sl::Program> variant(const std::vector<std::string>& names) const {
        std::lock_guard lock(mutex);
        auto it = variants.find(names);
        if (it != variants.end()) return it->second;
        Diagnostics diag{Collect{}};
        std::shared_ptr<const sl::Program> p;
        std::vector<sl::Token> tokens = sl::preprocess(source, name, options, diag);
        sl::NodePtr tree = sl::parse(tokens, diag);
        const sl::Node* shader = nullptr;
        std::vector<const sl::Node*> functions;
        for (const auto& d : tree->kids) {
            if (d->kind == sl::NodeKind::Function) functions.push_back(d.get());
            if (d->kind == sl::NodeKind::Shader && !shader) shader = d.get();
        }
        if (shader && diag.errorCount() == 0) p = sl::generate(*shader, functions, diag, names);
        variants[names] = p;
        return p;
    }
    mutable std::mutex mutex;
    mutable std::map<std::vector<std::string>, std::shared_ptr<const sl::Program>> variants;
};

std::shared_ptr<const CompiledShader> compileShaderSource(const std::string& source,
                                                          const std::string& name,
                                                          const SlCompileOptions& options,
                                                          Diagnostics& diag) {
    int before = diag.errorCount();
    std::vector<sl::Token> tokens = sl::preprocess(source, name, options, diag);
    sl::NodePtr tree = sl::parse(tokens, diag);
    if (diag.errorCount() != before) return nullptr;
    const sl::Node* shader = nullptr;
    std::vector<const sl::Node*> functions;
    for (const auto& d : tree->kids) {
        if (d->kind == sl::NodeKind::Function) functions.push_back(d.get());
        if (d->kind == sl::NodeKind::Shader) {
            if (shader)
                diag.warning(d->loc, "a second shader in the file ('" + d->name +
                                         "'): only the first, '" + shader->name + "', is used");
            else
                shader = d.get();
        }
    }
    if (!shader) {
        diag.error(SourceLoc{std::make_shared<const std::string>(name), 1, 1},
                   "no shader definition in the file");
        return nullptr;
    }
    auto program = sl::generate(*shader, functions, diag);
    if (!program) return nullptr;
    auto out = std::make_shared<CompiledShader>();
    out->program = std::move(program);
    out->source = source;
    out->name = name;
    out->options = options;
    return out;
}

std::shared_ptr<const CompiledShader> compileShaderFile(const std::string& path,
                                                        const SlCompileOptions& options,
                                                        Diagnostics& diag) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        diag.error(SourceLoc{std::make_shared<const std::string>(path), 0, 0},
                   "cannot open the file");
        return nullptr;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    return compileShaderSource(ss.str(), path, options, diag);
}

const std::string& shaderType(const CompiledShader& s) {
    return s.program->shaderType;
}
const std::string& shaderName(const CompiledShader& s) {
    return s.program->name;
}
std::string disassemble(const CompiledShader& s) {
    return sl::disassemble(*s.program);
}

namespace {

// Parameter values checked against the program once, at binding.
struct Binding {
    struct Value {
        size_t param;  // index in Program::params (variants number registers their own way)
        std::vector<float> floats;
        std::vector<std::string> strings;
    };
    std::vector<Value> values;
    std::vector<uint8_t> bound;  // per parameter: a value is given
    glm::mat4 shaderToCurrent{1.0f};

    Binding(const sl::Program& p, const std::vector<ShaderArgument>& args, Diagnostics* diag,
            const glm::mat4* toCurrent) {
        if (toCurrent) shaderToCurrent = *toCurrent;
        bound.assign(p.params.size(), 0);
        for (const ShaderArgument& a : args) {
            const sl::ShaderParam* param = nullptr;
            for (const sl::ShaderParam& sp : p.params)
                if (sp.name == a.name) param = &sp;
            if (!param) {
                if (diag)
                    diag->warning(SourceLoc{}, "shader '" + p.name + "' has no parameter '" +
                                                   a.name + "'; ignored");
                continue;
            }
            const sl::RegInfo& ri = p.regs[size_t(param->reg)];
            size_t want = size_t(sl::components(ri.type)) * size_t(ri.elements());
            bool isString = ri.type == sl::Type::String;
            size_t given = isString ? a.strings.size() : a.floats.size();
            if (given != want && !(isString && given >= 1)) {
                if (diag)
                    diag->warning(SourceLoc{}, "shader '" + p.name + "' parameter '" + a.name +
                                                   "' wants " + std::to_string(want) +
                                                   " values, given " + std::to_string(given) +
                                                   "; left at its default");
                continue;
            }
            Value v{size_t(param - p.params.data()), a.floats, a.strings};
            // Points, vectors and normals come in the shader's space; the program runs in
            // "current" space.
            if (ri.type == sl::Type::Point || ri.type == sl::Type::Vector ||
                ri.type == sl::Type::Normal) {
                glm::mat4 m = ri.type == sl::Type::Normal
                                  ? glm::transpose(glm::inverse(shaderToCurrent))
                                  : shaderToCurrent;
                float w = ri.type == sl::Type::Point ? 1.0f : 0.0f;
                for (size_t e = 0; e + 2 < v.floats.size(); e += 3) {
                    glm::vec4 q = m * glm::vec4(v.floats[e], v.floats[e + 1], v.floats[e + 2], w);
                    if (w != 0 && q.w != 0 && q.w != 1) q /= q.w;
                    v.floats[e] = q.x;
                    v.floats[e + 1] = q.y;
                    v.floats[e + 2] = q.z;
                }
            }
            values.push_back(std::move(v));
            bound[values.back().param] = 1;
        }
    }

    void apply(sl::Vm& vm) const {
        vm.shaderToCurrent = shaderToCurrent;
        for (const Value& v : values) {
            const int reg = vm.program().params[v.param].reg;
            if (!v.strings.empty()) {
                vm.str(reg) = v.strings[0];
                continue;
            }
            const sl::RegInfo& ri = vm.program().regs[size_t(reg)];
            const size_t comps = size_t(sl::components(ri.type));
            for (int e = 0; e < ri.elements(); ++e) {
                float* d = vm.data(reg, e);
                size_t n = ri.varying ? vm.points() : 1;
                for (size_t i = 0; i < n; ++i)
                    for (size_t c = 0; c < comps; ++c)
                        d[i * comps + c] = v.floats[size_t(e) * comps + c];
            }
        }
    }
};

// Primitive variables named like parameters replace their values (RISpec 3.2 §4.1 and §5.x),
// point by point where both vary.
void bindPrimvars(sl::Vm& vm, const ShadingGrid& grid) {
    if (grid.inputs.empty()) return;
    const sl::Program& p = vm.program();
    for (const sl::ShaderParam& param : p.params) {
        if (param.output) continue;
        const ShadingVar* in = grid.findInput(param.name);
        const sl::RegInfo& ri = p.regs[size_t(param.reg)];
        if (!in || ri.type == sl::Type::String) continue;
        const size_t comps = size_t(sl::components(ri.type));
        if (size_t(in->components) != comps * size_t(ri.elements())) continue;
        const size_t n = vm.points();
        if (!in->uniform && !ri.varying) {
            // Only when no varying variant compiled (the shader uses it as a uniform).
            runtimeWarningOnce(SourceLoc{}, "primitive variable \"" + in->name +
                                                "\" varies but shader \"" + p.name +
                                                "\" needs parameter \"" + param.name +
                                                "\" uniform; its first value is used");
        }
        for (int e = 0; e < ri.elements(); ++e) {
            float* d = vm.data(param.reg, e);
            for (size_t i = 0; i < (ri.varying ? n : 1); ++i) {
                size_t from = in->uniform ? 0 : i;
                for (size_t c = 0; c < comps; ++c)
                    d[i * comps + c] =
                        in->values[from * size_t(in->components) + size_t(e) * comps + c];
            }
        }
    }
}

// Output parameters become the grid's outputs (AOVs, and what message passing reads).
void collectOutputs(sl::Vm& vm, ShadingGrid& grid) {
    const sl::Program& p = vm.program();
    for (const sl::ShaderParam& param : p.params) {
        if (!param.output) continue;
        const sl::RegInfo& ri = p.regs[size_t(param.reg)];
        if (ri.type == sl::Type::String) continue;
        const size_t comps = size_t(sl::components(ri.type)), n = ri.varying ? vm.points() : 1;
        ShadingVar* out = grid.findOutput(param.name);
        if (!out) {
            grid.outputs.emplace_back();
            out = &grid.outputs.back();
            out->name = param.name;
        }
        out->components = int(comps) * ri.elements();
        out->uniform = !ri.varying;
        out->values.resize(n * size_t(out->components));
        for (int e = 0; e < ri.elements(); ++e) {
            const float* d = vm.data(param.reg, e);
            for (size_t i = 0; i < n; ++i)
                for (size_t c = 0; c < comps; ++c)
                    out->values[i * size_t(out->components) + size_t(e) * comps + c] =
                        d[i * comps + c];
        }
    }
}

// True when a program reads no light (no illuminance or gather loop, none of the calls that
// bring light): its Ci is light of its own (Shader::lightIndependent). One pass over the code.
static bool readsNoLight(const sl::Program& program) {
    static const std::set<std::string> kReadsLight = {
        "diffuse",         "specular",   "specularbrdf", "phong",   "ambient",
        "indirectdiffuse", "occlusion",  "trace",        "caustic", "photonmap",
        "transmission",    "visibility", "shadow"};
    const auto& table = sl::builtins();
    for (const sl::Instr& in : program.code) {
        if (in.op == sl::Op::IllumBegin || in.op == sl::Op::GatherBegin) return false;
        if (in.op == sl::Op::Call && in.fn >= 0 && size_t(in.fn) < table.size() &&
            kReadsLight.count(table[size_t(in.fn)].name))
            return false;
    }
    return true;
}

class SlSurface : public Shader {
  public:
    SlSurface(std::shared_ptr<const CompiledShader> s, Binding b)
        : shader_(std::move(s)),
          binding_(std::move(b)),
          lightIndependent_(readsNoLight(*shader_->program)) {}
    void run(ShadingGrid& grid, const ShadingServices& services) const override {
        grid.Ci.resize(grid.count());
        grid.Oi.resize(grid.count());
        sl::Vm vm(programFor(grid), grid, &services);
        vm.shaderToCurrent = binding_.shaderToCurrent;
        vm.runDefaults(&binding_.bound);
        binding_.apply(vm);
        bindPrimvars(vm, grid);
        vm.run();
        collectOutputs(vm, grid);
    }
    bool calls(const std::string& name) const override {
        const auto& table = sl::builtins();
        for (const sl::Instr& in : shader_->program->code)
            if (in.op == sl::Op::Call && in.fn >= 0 && size_t(in.fn) < table.size() &&
                name == table[size_t(in.fn)].name)
                return true;
        return false;
    }
    bool lightIndependent() const override { return lightIndependent_; }
    bool writes(const std::string& global) const override {
        const sl::Program& p = *shader_->program;
        auto g = p.globals.find(global);
        return g != p.globals.end() && size_t(g->second) < p.written.size() &&
               p.written[size_t(g->second)];
    }

    bool parameter(const std::string& name, ShaderValue& out) const override {
        const sl::Program& p = *shader_->program;
        const sl::ShaderParam* param = nullptr;
        for (const sl::ShaderParam& sp : p.params)
            if (sp.name == name) param = &sp;
        if (!param) return false;
        // Its default (which may read globals: those of a one-point grid) and the binding.
        ShadingGrid one;
        one.nu = one.nv = 0;
        sl::Vm vm(p, one, nullptr);
        vm.shaderToCurrent = binding_.shaderToCurrent;
        vm.runDefaults(&binding_.bound);
        binding_.apply(vm);
        const sl::RegInfo& ri = p.regs[size_t(param->reg)];
        out = ShaderValue{};
        if (ri.type == sl::Type::String) {
            out.strings = {vm.str(param->reg)};
            return true;
        }
        const size_t comps = size_t(sl::components(ri.type));
        for (int e = 0; e < ri.elements(); ++e) {
            const float* d = vm.data(param->reg, e);
            out.floats.insert(out.floats.end(), d, d + comps);
        }
        return true;
    }

  private:
    // The program, or a variant with the uniform parameters that varying primitive variables
    // of this grid bind to made varying (RenderMan binds them point by point).
    const sl::Program& programFor(const ShadingGrid& grid) const {
        const sl::Program& p = *shader_->program;
        if (grid.inputs.empty()) return p;
        std::vector<std::string> names;
        for (const sl::ShaderParam& param : p.params) {
            const sl::RegInfo& ri = p.regs[size_t(param.reg)];
            if (param.output || ri.varying || ri.type == sl::Type::String) continue;
            const ShadingVar* in = grid.findInput(param.name);
            if (in && !in->uniform) names.push_back(param.name);
        }
        if (names.empty()) return p;
        auto v = shader_->variant(names);
        return v ? *v : p;
    }

    std::shared_ptr<const CompiledShader> shader_;
    Binding binding_;
    bool lightIndependent_;  // once, when bound: ray hits ask it for every group of hits
};

class SlLight : public LightShader {
  public:
    SlLight(std::shared_ptr<const CompiledShader> s, Binding b)
        : shader_(std::move(s)), binding_(std::move(b)) {}
    void illuminate(const ShadingGrid& grid, LightSample& out,
                    const ShadingServices* services) const override {
        // A light reads the grid and writes only its own registers.
        ShadingGrid& g = const_cast<ShadingGrid&>(grid);
        sl::Vm vm(*shader_->program, g, services);
        vm.shaderToCurrent = binding_.shaderToCurrent;
        vm.runDefaults(&binding_.bound);
        binding_.apply(vm);
        vm.run();
        const size_t n = grid.count();
        out.Cl.assign(n, ShadeVec(0.0f));
        out.L.assign(n, ShadeVec(0.0f));
        out.ambient = !vm.illuminated();
        // Its parameters (uniform ones), for lightsource() in the surface's illuminance. The
        // sample is reused grid after grid: names are kept, values rewritten in place.
        size_t k = 0;
        for (const sl::ShaderParam& param : vm.program().params) {
            const sl::RegInfo& ri = vm.program().regs[size_t(param.reg)];
            if (ri.type == sl::Type::String || ri.varying) continue;
            if (k == out.params.size()) out.params.emplace_back();
            ShadingVar& v = out.params[k++];
            if (v.name != param.name) v.name = param.name;
            const int comps = sl::components(ri.type);
            v.components = comps * ri.elements();
            v.uniform = true;
            v.values.resize(size_t(v.components));
            for (int e = 0; e < ri.elements(); ++e) {
                const float* d = vm.data(param.reg, e);
                std::copy(d, d + comps, v.values.begin() + long(e * comps));
            }
        }
        out.params.resize(k);
        out.category.clear();
        for (const sl::ShaderParam& param : vm.program().params)
            if (param.name == "__category" &&
                vm.program().regs[size_t(param.reg)].type == sl::Type::String)
                out.category = vm.str(param.reg);
        const auto& globals = vm.program().globals;
        auto Cl = globals.find("Cl"), L = globals.find("L");
        if (Cl != globals.end()) {
            const float* d = vm.data(Cl->second);
            const size_t st = vm.stride(Cl->second);
            for (size_t i = 0; i < n; ++i)
                out.Cl[i] = ShadeVec(d[i * st], d[i * st + 1], d[i * st + 2]);
        }
        if (L != globals.end()) {
            // The shader's L runs from the light to the surface; the renderer's the other way.
            const float* d = vm.data(L->second);
            const size_t st = vm.stride(L->second);
            for (size_t i = 0; i < n; ++i)
                out.L[i] = -ShadeVec(d[i * st], d[i * st + 1], d[i * st + 2]);
        }
    }

  private:
    std::shared_ptr<const CompiledShader> shader_;
    Binding binding_;
};

}  // namespace

std::shared_ptr<const Shader> bindShader(std::shared_ptr<const CompiledShader> shader,
                                         const std::vector<ShaderArgument>& arguments,
                                         Diagnostics* diag, const glm::mat4* shaderToCurrent) {
    if (!shader) return nullptr;
    Binding b(*shader->program, arguments, diag, shaderToCurrent);
    return std::make_shared<SlSurface>(std::move(shader), std::move(b));
}

std::shared_ptr<const LightShader> bindLightShader(std::shared_ptr<const CompiledShader> shader,
                                                   const std::vector<ShaderArgument>& arguments,
                                                   Diagnostics* diag,
                                                   const glm::mat4* shaderToCurrent) {
    if (!shader) return nullptr;
    Binding b(*shader->program, arguments, diag, shaderToCurrent);
    return std::make_shared<SlLight>(std::move(shader), std::move(b));
}

}  // namespace reyes
