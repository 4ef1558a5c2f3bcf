// libFuzzer target for the shading-language front end: any bytes as a shader source must give
// diagnostics, never a crash, a hang or unbounded memory. #include is confined to a folder that
// does not exist, so the target reads no files.
#include <cstddef>
#include <cstdint>
#include <string>

#include "shading/compiler.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::string source(reinterpret_cast<const char*>(data), size);
    reyes::SlCompileOptions options;
    options.includePath.push_back("/nonexistent-reyes-fuzz");
    reyes::SlDiagnostics diag;
    std::string tree;
    reyes::checkShaderSource(source, "/nonexistent-reyes-fuzz/fuzz.sl", options, diag, &tree);
    return 0;
}
