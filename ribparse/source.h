// Byte sources for the RIB reader: files, standard input, memory, generators, and transparent
// gzip decompression (zlib).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace reyes {

/// A stream of bytes read in chunks.
class ByteSource {
public:
    virtual ~ByteSource() = default;
    /// Reads up to `n` bytes into `dst`; returns 0 at the end. On a read error returns 0 and
    /// error() says why.
    virtual size_t read(char* dst, size_t n) = 0;
    /// Why reading stopped early, or "" after a clean end.
    const std::string& error() const { return error_; }
    /// Bytes consumed from the underlying file or stream (compressed bytes for gzip).
    virtual uint64_t rawBytes() const = 0;
    /// Size of the underlying file if known, else 0 (for progress bars).
    virtual uint64_t rawSize() const { return 0; }

protected:
    std::string error_;
};

/// Opens a file (or standard input for "-"). Returns null and sets `error` on failure.
std::unique_ptr<ByteSource> openFileSource(const std::string& path, std::string* error);
/// Reads from a file descriptor that stays owned by the caller.
std::unique_ptr<ByteSource> fdSource(int fd);
/// Reads a copy of `data`.
std::unique_ptr<ByteSource> memorySource(std::string data);
/// Pulls bytes from `generate(dst, n)` until it returns 0 (streams without storage).
std::unique_ptr<ByteSource> generatorSource(std::function<size_t(char*, size_t)> generate);
/// Wraps `inner` so that gzip-compressed data (detected by its magic bytes) is inflated;
/// other data passes through unchanged.
std::unique_ptr<ByteSource> autoDecompress(std::unique_ptr<ByteSource> inner);

}  // namespace reyes
