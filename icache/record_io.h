// A record as the words of a cache file (icache/cache_file.cpp), for files that hold records
// among other things (the renderer's shot caches).
#pragma once

#include <cstddef>

#include "icache/record.h"

namespace icache {

/// Words per record in the newest format (floats, three of them integers' bits).
constexpr size_t kRecordWords = 68;
void packRecord(const Record& r, float* words);
/// False where the words are not a valid record (not finite, a zero normal or radius).
/// `count`: kRecordWords, or an older format's (63, 41).
bool unpackRecord(const float* words, size_t count, Record& r);

}  // namespace icache
