// Merging cache files that several processes (a farm's tasks) made for the same world into
// one: the same file whatever the order of the inputs, with duplicates dropped.
#pragma once

#include <string>
#include <vector>

namespace icache {

struct MergeResult {
    size_t read = 0;        ///< records in all inputs
    size_t duplicates = 0;  ///< dropped: within `tolerance` of a record kept
    size_t written = 0;
};

/// Reads every input (all written for one scene key, or none), orders the records by their
/// bits (so the inputs' order does not matter), keeps each record unless one kept before it
/// lies within `tolerance` x the smaller of their R_i with a normal within 1 degree (then it
/// is a duplicate: the same point sampled twice, or one file's records read into another),
/// and writes `output` atomically with the inputs' scene key.
bool mergeCacheFiles(const std::vector<std::string>& inputs, const std::string& output,
                     float tolerance, MergeResult& result, std::string& error);

}  // namespace icache
