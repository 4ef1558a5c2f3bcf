// slc: compiles shading-language source files (checking them) and dumps their compiled form.
//
//   slc [-I DIR]... [-D NAME[=VALUE]]... [--dump] FILE.sl ...
//
// Exit status 0 when every file is free of errors, 1 when one has errors, 2 for a bad command
// line. Diagnostics go to stderr as "file.sl:LINE:COL: error: message".
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "shading/compiler.h"

namespace {

void usage(FILE* to) {
    std::fprintf(to,
                 "usage: slc [-I DIR]... [-D NAME[=VALUE]]... [--dump] FILE.sl ...\n"
                 "  -I DIR     look for #include files in DIR too\n"
                 "  -D NAME    define a preprocessor macro (NAME=VALUE gives it a value)\n"
                 "  --dump     print the syntax tree and the compiled program on stdout\n");
}

}  // namespace

int main(int argc, char** argv) {
    reyes::SlCompileOptions options;
    std::vector<std::string> files;
    bool dump = false;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--help" || a == "-h") {
            usage(stdout);
            return 0;
        }
        if (a == "--dump") {
            dump = true;
        } else if (a == "-I" || a == "-D") {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "slc: %s needs a value\n", a.c_str());
                return 2;
            }
            std::string v = argv[++i];
            if (a == "-I") {
                options.includePath.push_back(v);
            } else {
                size_t eq = v.find('=');
                options.defines.emplace_back(v.substr(0, eq),
                                             eq == std::string::npos ? "" : v.substr(eq + 1));
            }
        } else if (a.size() > 2 && (a.rfind("-I", 0) == 0 || a.rfind("-D", 0) == 0)) {
            std::string v = a.substr(2);
            if (a[1] == 'I') {
                options.includePath.push_back(v);
            } else {
                size_t eq = v.find('=');
                options.defines.emplace_back(v.substr(0, eq),
                                             eq == std::string::npos ? "" : v.substr(eq + 1));
            }
        } else if (!a.empty() && a[0] == '-') {
            std::fprintf(stderr, "slc: unknown option %s\n", a.c_str());
            usage(stderr);
            return 2;
        } else {
            files.push_back(a);
        }
    }
    if (files.empty()) {
        usage(stderr);
        return 2;
    }
    bool ok = true;
    for (const std::string& f : files) {
        reyes::Diagnostics diag{reyes::Collect{}};
        std::string tree;
        bool fileOk = reyes::checkShaderFile(f, options, diag, dump ? &tree : nullptr);
        std::shared_ptr<const reyes::CompiledShader> compiled;
        if (fileOk) {
            compiled = reyes::compileShaderFile(f, options, diag);
            fileOk = compiled != nullptr;
        }
        std::fputs(diag.text().c_str(), stderr);
        if (dump) {
            std::fputs(tree.c_str(), stdout);
            if (compiled) std::fputs(reyes::disassemble(*compiled).c_str(), stdout);
        }
        ok = ok && fileOk;
    }
    return ok ? 0 : 1;
}
