// libFuzzer target for the shading-language compiler: any bytes as a shader source must give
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
    reyes::Diagnostics diag{reyes::Collect{}};
    std::string tree;
    if (reyes::checkShaderSource(source, "/nonexistent-reyes-fuzz/fuzz.sl", options, diag, &tree))
        reyes::compileShaderSource(source, "/nonexistent-reyes-fuzz/fuzz.sl", options, diag);
    return 0;
}
