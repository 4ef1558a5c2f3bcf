#include "source.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <vector>

namespace reyes {

namespace {

class FdSource : public ByteSource {
public:
    FdSource(int fd, bool owned) : fd_(fd), owned_(owned) {
        struct stat st;
        if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) size_ = uint64_t(st.st_size);
    }
    ~FdSource() override {
        if (owned_) close(fd_);
    }
    size_t read(char* dst, size_t n) override {
        for (;;) {
            ssize_t got = ::read(fd_, dst, n);
            if (got >= 0) {
                bytes_ += uint64_t(got);
                return size_t(got);
            }
            if (errno == EINTR) continue;
            error_ = std::strerror(errno);
            return 0;
        }
    }
    uint64_t rawBytes() const override { return bytes_; }
    uint64_t rawSize() const override { return size_; }

private:
    int fd_;
    bool owned_;
    uint64_t bytes_ = 0;
    uint64_t size_ = 0;
};

class MemorySource : public ByteSource {
public:
    explicit MemorySource(std::string data) : data_(std::move(data)) {}
    size_t read(char* dst, size_t n) override {
        size_t k = std::min(n, data_.size() - pos_);
        std::memcpy(dst, data_.data() + pos_, k);
        pos_ += k;
        return k;
    }
    uint64_t rawBytes() const override { return pos_; }
    uint64_t rawSize() const override { return data_.size(); }

private:
    std::string data_;
    size_t pos_ = 0;
};

class GeneratorSource : public ByteSource {
public:
    explicit GeneratorSource(std::function<size_t(char*, size_t)> g) : generate_(std::move(g)) {}
    size_t read(char* dst, size_t n) override {
        size_t k = generate_(dst, n);
        bytes_ += k;
        return k;
    }
    uint64_t rawBytes() const override { return bytes_; }

private:
    std::function<size_t(char*, size_t)> generate_;
    uint64_t bytes_ = 0;
};

// Inflates gzip data; `prefix` holds bytes already read from `inner` while sniffing the magic.
// Concatenated gzip members are inflated one after another, as gzip(1) does.
class GzipSource : public ByteSource {
public:
    GzipSource(std::unique_ptr<ByteSource> inner, std::string prefix)
        : inner_(std::move(inner)), in_(1 << 16) {
        std::memset(&z_, 0, sizeof z_);
        ok_ = inflateInit2(&z_, 16 + MAX_WBITS) == Z_OK;
        if (!ok_) error_ = "cannot initialise zlib";
        std::memcpy(in_.data(), prefix.data(), prefix.size());
        z_.next_in = reinterpret_cast<Bytef*>(in_.data());
        z_.avail_in = unsigned(prefix.size());
    }
    ~GzipSource() override { inflateEnd(&z_); }

    size_t read(char* dst, size_t n) override {
        if (!ok_ || done_) return 0;
        z_.next_out = reinterpret_cast<Bytef*>(dst);
        z_.avail_out = unsigned(std::min<size_t>(n, 1u << 30));
        while (z_.avail_out > 0) {
            if (z_.avail_in == 0 && !refill()) {
                if (!inputEnded_) break;
                // The data ended; an end in the middle of a member is a truncated file.
                if (midMember_) error_ = "truncated gzip data";
                done_ = true;
                break;
            }
            int rc = inflate(&z_, Z_NO_FLUSH);
            if (rc == Z_STREAM_END) {
                midMember_ = false;
                // Another member may follow; reset and go on if any input remains.
                if (z_.avail_in == 0 && !refill()) {
                    done_ = true;
                    break;
                }
                inflateReset(&z_);
                midMember_ = true;
                continue;
            }
            if (rc == Z_BUF_ERROR && z_.avail_in == 0) continue;
            if (rc != Z_OK) {
                error_ = std::string("corrupt gzip data: ") + (z_.msg ? z_.msg : "inflate failed");
                ok_ = false;
                break;
            }
            midMember_ = true;
        }
        return n - z_.avail_out;
    }
    uint64_t rawBytes() const override { return inner_->rawBytes(); }
    uint64_t rawSize() const override { return inner_->rawSize(); }

private:
    bool refill() {
        size_t got = inner_->read(in_.data(), in_.size());
        if (got == 0) {
            inputEnded_ = true;
            if (!inner_->error().empty()) {
                error_ = inner_->error();
                ok_ = false;
            }
            return false;
        }
        z_.next_in = reinterpret_cast<Bytef*>(in_.data());
        z_.avail_in = unsigned(got);
        return true;
    }

    std::unique_ptr<ByteSource> inner_;
    std::vector<char> in_;
    z_stream z_;
    bool ok_ = false;
    bool done_ = false;
    bool inputEnded_ = false;
    bool midMember_ = true;
};

// Replays already-sniffed bytes, then reads the rest from `inner`.
class PrefixSource : public ByteSource {
public:
    PrefixSource(std::unique_ptr<ByteSource> inner, std::string prefix)
        : inner_(std::move(inner)), prefix_(std::move(prefix)) {}
    size_t read(char* dst, size_t n) override {
        if (pos_ < prefix_.size()) {
            size_t k = std::min(n, prefix_.size() - pos_);
            std::memcpy(dst, prefix_.data() + pos_, k);
            pos_ += k;
            return k;
        }
        size_t got = inner_->read(dst, n);
        if (got == 0) error_ = inner_->error();
        return got;
    }
    uint64_t rawBytes() const override { return inner_->rawBytes(); }
    uint64_t rawSize() const override { return inner_->rawSize(); }

private:
    std::unique_ptr<ByteSource> inner_;
    std::string prefix_;
    size_t pos_ = 0;
};

}  // namespace

std::unique_ptr<ByteSource> openFileSource(const std::string& path, std::string* error) {
    if (path == "-") return std::make_unique<FdSource>(0, false);
    int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        if (error) *error = std::strerror(errno);
        return nullptr;
    }
    struct stat st;
    if (fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
        close(fd);
        if (error) *error = "is a directory";
        return nullptr;
    }
    return std::make_unique<FdSource>(fd, true);
}

std::unique_ptr<ByteSource> fdSource(int fd) { return std::make_unique<FdSource>(fd, false); }

std::unique_ptr<ByteSource> memorySource(std::string data) {
    return std::make_unique<MemorySource>(std::move(data));
}

std::unique_ptr<ByteSource> generatorSource(std::function<size_t(char*, size_t)> generate) {
    return std::make_unique<GeneratorSource>(std::move(generate));
}

std::unique_ptr<ByteSource> autoDecompress(std::unique_ptr<ByteSource> inner) {
    std::string prefix;
    char buf[2];
    while (prefix.size() < 2) {
        size_t got = inner->read(buf, 2 - prefix.size());
        if (got == 0) break;
        prefix.append(buf, got);
    }
    if (prefix.size() == 2 && uint8_t(prefix[0]) == 0x1f && uint8_t(prefix[1]) == 0x8b)
        return std::make_unique<GzipSource>(std::move(inner), std::move(prefix));
    return std::make_unique<PrefixSource>(std::move(inner), std::move(prefix));
}

}  // namespace reyes
