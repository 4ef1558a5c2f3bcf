// Primitive-variable counts per storage class for each geometric primitive, and the
// consistency checks of the primitives' own arrays (RISpec 3.2 §5.x). Private to ribparse.
#pragma once

#include <cstdint>
#include <string>

#include "request.h"

namespace reyes {

/// Number of values of each storage class a primitive takes.
struct PrimvarCounts {
    int64_t uniform = 1;
    int64_t varying = 1;
    int64_t vertex = 1;
    int64_t faceVarying = 1;

    int64_t forClass(StorageClass c) const;
};

/// What a geometric request needs checked.
enum class PrimitiveCheck { NotPrimitive, Checked, Unchecked };
PrimitiveCheck primitiveKind(const std::string& request);

/// Computes the counts for primitive `r` (the current Basis steps are `ustep`, `vstep`).
/// Returns false with the reason in `error` when the primitive's own arrays are inconsistent.
bool primitiveCounts(const Request& r, int ustep, int vstep, PrimvarCounts& counts,
                     std::string& error);

/// Checks TrimCurve's arrays against each other.
bool checkTrimCurve(const Request& r, std::string& error);

}  // namespace reyes
