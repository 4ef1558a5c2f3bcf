#include "image.h"

#include <Imath/half.h>
#include <ImfChannelList.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIntAttribute.h>
#include <ImfMatrixAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <ImfThreading.h>
#include <OpenColorIO/OpenColorIO.h>
#include <png.h>
#include <tiffio.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "reyes/ocio_config.h"  // kShippedOcioConfig, generated from ocio_config.ocio
#include "util/file_replace.h"
#include "util/hash.h"
#include "util/parallel.h"

namespace reyes {

namespace OCIO = OCIO_NAMESPACE;
namespace fs = std::filesystem;

FrameBuffer::FrameBuffer(int w, int h, std::vector<std::string> channels, int y0)
    : width_(w),
      height_(h),
      y0_(y0),
      names_(std::move(channels)),
      data_(size_t(w) * size_t(h) * names_.size(), 0.0f) {}

int FrameBuffer::channel(const std::string& name) const {
    for (size_t i = 0; i < names_.size(); ++i)
        if (names_[i] == name) return int(i);
    return -1;
}

float quantize(float v, const Quantization& q, float noise) {
    if (q.one == 0) return v;
    float x = std::round(float(q.zero) + float(q.one - q.zero) * v + q.dither * noise);
    return std::clamp(x, float(q.min), float(q.max));
}

namespace {

// Per-pixel noise in [-1, 1), the same for a pixel whatever the thread or bucket.
float ditherNoise(int x, int y, int c) {
    uint32_t h = uint32_t(x) * 0x8da6b343u ^ uint32_t(y) * 0xd8163841u ^ uint32_t(c) * 0xcb1ab31fu;
    return float(hash32(h) >> 8) * (2.0f / 16777216.0f) - 1.0f;
}

float expose(float v, const RenderOptions& o) {
    // RISpec Exposure: (gain * v)^(1/gamma).
    v *= o.gain;
    if (o.gamma != 1 && v > 0) v = std::pow(v, 1.0f / o.gamma);
    return v;
}

// A temporary file beside `path`, renamed over it when complete.
struct AtomicFile {
    std::string path, temp;
    TemporaryFileGuard guard;  // removed if a signal stops the render
    explicit AtomicFile(const std::string& p) : path(p), temp(temporaryName(p)), guard(temp) {}
    bool commit(std::string& error) {
        if (std::rename(temp.c_str(), path.c_str()) != 0) {
            error = "cannot rename " + temp + " to " + path + ": " + std::strerror(errno);
            std::remove(temp.c_str());
            return false;
        }
        return true;
    }
    void abandon() { std::remove(temp.c_str()); }
};

bool ensureFolder(const std::string& path, std::string& error) {
    fs::path dir = fs::path(path).parent_path();
    if (dir.empty()) return true;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) {
        error = "cannot create folder " + dir.string() + ": " + ec.message();
        return false;
    }
    return true;
}

// OpenEXR's thread pool, sized once for the encoders' threads.
int encoderThreads(int wanted) {
    const int threads =
        wanted > 0 ? wanted : int(std::max(1u, std::thread::hardware_concurrency()));
    if (threads < 2) return 0;
    static std::once_flag sized;
    std::call_once(sized, [] {
        Imf::setGlobalThreadCount(int(std::max(1u, std::thread::hardware_concurrency())));
    });
    return threads;
}

// The output's values in [crop] as floats, channel-interleaved, exposure applied to colour.
std::vector<float> gather(const OutputPlan& plan, const FrameBuffer& fb, const RenderOptions& o,
                          int x0, int x1, int y0, int y1) {
    size_t nc = plan.source.size();
    std::vector<float> out(size_t(x1 - x0) * size_t(y1 - y0) * nc);
    size_t k = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const float* p = fb.pixel(x, y);
            for (size_t c = 0; c < nc; ++c) {
                float v = plan.source[c] >= 0 ? p[plan.source[c]] : 0.0f;
                out[k++] = plan.isColor[c] ? expose(v, o) : v;
            }
        }
    return out;
}

Imf::Compression exrCompression(const std::string& name, bool& ok) {
    ok = true;
    if (name == "none") return Imf::NO_COMPRESSION;
    if (name == "rle") return Imf::RLE_COMPRESSION;
    if (name == "zips") return Imf::ZIPS_COMPRESSION;
    if (name == "zip") return Imf::ZIP_COMPRESSION;
    if (name == "piz") return Imf::PIZ_COMPRESSION;
    if (name == "pxr24") return Imf::PXR24_COMPRESSION;
    if (name == "b44") return Imf::B44_COMPRESSION;
    if (name == "b44a") return Imf::B44A_COMPRESSION;
    if (name == "dwaa") return Imf::DWAA_COMPRESSION;
    if (name == "dwab") return Imf::DWAB_COMPRESSION;
    ok = false;
    return Imf::ZIP_COMPRESSION;
}

Imath::M44f toImath(const Mat4& m) {
    // Imath uses row vectors; GLM's column-major storage is that matrix row by row.
    Imath::M44f r;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) r[i][j] = m[i][j];
    return r;
}

// The rows of `band` that fall in [y0, y1), as a half-open range (empty: first >= last).
void bandRows(const FrameBuffer& band, int y0, int y1, int& first, int& last) {
    first = std::max(band.y0(), y0);
    last = std::min(band.y0() + band.height(), y1);
}

// OpenEXR's header is written before the pixels, but the render time is known only at the
// end: the header gets a placeholder, and finish() overwrites its four bytes in place (an
// attribute is name\0 type\0 int32 size, then the value; the header precedes every pixel).
constexpr char kRenderTimeAttribute[] = "renderTime\0float\0\4\0\0\0";
constexpr size_t kRenderTimeAttributeSize = sizeof kRenderTimeAttribute - 1;

bool patchRenderTime(const std::string& path, float seconds) {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    std::vector<char> head(65536);
    f.read(head.data(), std::streamsize(head.size()));
    head.resize(size_t(f.gcount()));
    auto at = std::search(head.begin(), head.end(), kRenderTimeAttribute,
                          kRenderTimeAttribute + kRenderTimeAttributeSize);
    if (at == head.end()) return false;
    f.clear();
    f.seekp(std::streamoff(at - head.begin()) + std::streamoff(kRenderTimeAttributeSize));
    f.write(reinterpret_cast<const char*>(&seconds), 4);
    return bool(f);
}

// What every writer keeps: its display, the options, and the file under its temporary name,
// removed unless commit() renamed it (the derived writers close their handles first).
class FileWriter : public ImageWriter {
  protected:
    FileWriter(const OutputPlan& plan, const RenderOptions& o)
        : plan_(plan), o_(o), file_(plan.display.name) {}
    ~FileWriter() override {
        if (!done_) file_.abandon();
    }
    bool commit(std::string& error) {
        done_ = true;
        return file_.commit(error);
    }

    const OutputPlan& plan_;
    const RenderOptions& o_;
    AtomicFile file_;
    bool done_ = false;
};

class ExrWriter final : public FileWriter {
  public:
    ExrWriter(const OutputPlan& plan, const RenderOptions& o) : FileWriter(plan, o) {}
    ~ExrWriter() override { out_.reset(); }

    bool open(int width, int height, const ImageMetadata& meta, std::string& error) {
        const DisplaySpec& d = plan_.display;
        x0_ = meta.cropX0, x1_ = meta.cropX1, y0_ = meta.cropY0, y1_ = meta.cropY1;
        if (x1_ <= x0_ || y1_ <= y0_) {
            error = "the crop window is empty";
            return false;
        }
        std::string comp =
            d.params.getString("exrcompression", d.params.getString("compression", "zip"));
        bool okComp;
        Imf::Compression compression = exrCompression(comp, okComp);
        if (!okComp) {
            error = "unknown EXR compression \"" + comp + "\"";
            return false;
        }
        std::string pixelType = d.params.getString("exrpixeltype", "");
        Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(width - 1, height - 1));
        Imath::Box2i data(Imath::V2i(x0_, y0_), Imath::V2i(x1_ - 1, y1_ - 1));
        Imf::Header header(display, data);
        header.compression() = compression;
        Imf::addWorldToCamera(header, toImath(meta.worldToCamera));
        Imf::addWorldToNDC(header, toImath(meta.worldToNDC));
        header.insert("software", Imf::StringAttribute("reyes " REYES_VERSION_STRING));
        header.insert("renderTime", Imf::FloatAttribute(0.0f));  // patched by finish()
        header.insert("frame", Imf::IntAttribute(meta.frame));
        const size_t nc = plan_.names.size();
        isFloat_.resize(nc);
        for (size_t c = 0; c < nc; ++c) {
            // Depth and data are float; colours half unless asked otherwise.
            isFloat_[c] = pixelType == "float" ||
                          (pixelType != "half" && !plan_.isColor[c] && plan_.names[c] != "A");
            header.channels().insert(plan_.names[c],
                                     Imf::Channel(isFloat_[c] ? Imf::FLOAT : Imf::HALF));
        }
        try {
            // Compression in OpenEXR's own threads (line blocks written in order: the same
            // file however the rows arrive).
            out_ = std::make_unique<Imf::OutputFile>(file_.temp.c_str(), header,
                                                     encoderThreads(meta.threads));
        } catch (const std::exception& e) {
            file_.abandon();
            error = e.what();
            return false;
        }
        return true;
    }

    bool write(const FrameBuffer& band, std::string& error) override {
        int first, last;
        bandRows(band, y0_, y1_, first, last);
        if (first >= last) return true;
        const std::vector<float> values = gather(plan_, band, o_, x0_, x1_, first, last);
        const size_t nc = plan_.names.size(), w = size_t(x1_ - x0_);
        const size_t pixels = values.size() / nc;
        halves_.resize(nc);
        Imf::FrameBuffer frame;
        for (size_t c = 0; c < nc; ++c) {
            if (isFloat_[c]) {
                // Offset so that the slice addresses pixel (x0, first) at the start of `values`.
                char* base =
                    const_cast<char*>(reinterpret_cast<const char*>(values.data() + c)) -
                    (ptrdiff_t(first) * ptrdiff_t(w) + x0_) * ptrdiff_t(nc * sizeof(float));
                frame.insert(plan_.names[c], Imf::Slice(Imf::FLOAT, base, nc * sizeof(float),
                                                        nc * sizeof(float) * w));
            } else {
                std::vector<half>& h = halves_[c];
                h.resize(pixels);
                for (size_t i = 0; i < pixels; ++i) h[i] = half(values[i * nc + c]);
                char* base = reinterpret_cast<char*>(h.data()) -
                             (ptrdiff_t(first) * ptrdiff_t(w) + x0_) * ptrdiff_t(sizeof(half));
                frame.insert(plan_.names[c],
                             Imf::Slice(Imf::HALF, base, sizeof(half), sizeof(half) * w));
            }
        }
        try {
            out_->setFrameBuffer(frame);
            out_->writePixels(last - first);
        } catch (const std::exception& e) {
            error = e.what();
            return false;
        }
        return true;
    }

    bool finish(const ImageMetadata& meta, std::string& error) override {
        try {
            out_.reset();  // the line offset table, and the file closed
        } catch (const std::exception& e) {
            error = e.what();
            return false;
        }
        if (!patchRenderTime(file_.temp, float(meta.renderSeconds))) {
            error = "cannot write the render time into " + file_.temp;
            return false;
        }
        return commit(error);
    }

  private:
    std::unique_ptr<Imf::OutputFile> out_;
    std::vector<uint8_t> isFloat_;
    std::vector<std::vector<half>> halves_;
    int x0_ = 0, x1_ = 0, y0_ = 0, y1_ = 0;
};

class TiffWriter final : public FileWriter {
  public:
    TiffWriter(const OutputPlan& plan, const RenderOptions& o) : FileWriter(plan, o) {}
    ~TiffWriter() override {
        if (tif_) TIFFClose(tif_);
    }

    bool open(int width, int height, std::string& error) {
        // 8 or 16 bits as Quantize says ("one" 255 or 65535), float for one = 0. A Display's
        // own "quantize" [zero one min max] (PRMan's, Aqsis's) applies to all its channels,
        // AOVs too (a normal as [128 255 0 255]); without it AOVs are written as they are
        // where the file holds floats, else quantized like colour.
        q_ = o_.colorQuantize;
        if (auto it = o_.channelQuantize.find(plan_.display.mode); it != o_.channelQuantize.end()) {
            q_ = it->second;
            own_ = true;
        }
        if (const Param* p = plan_.display.params.find("quantize")) {
            std::vector<float> v;
            if (p->isFloat())
                v = p->floats;
            else if (p->isInt())
                v.assign(p->ints.begin(), p->ints.end());
            if (v.size() == 4) {
                q_.zero = int(v[0]);
                q_.one = int(v[1]);
                q_.min = int(v[2]);
                q_.max = int(v[3]);
                own_ = true;
            }
        }
        bits_ = q_.one == 0 ? 32 : q_.one > 255 ? 16 : 8;
        width_ = width;
        const size_t nc = plan_.names.size();
        tif_ = TIFFOpen(file_.temp.c_str(), "w");
        if (!tif_) {
            error = "cannot open " + file_.temp + " for writing";
            return false;
        }
        TIFFSetField(tif_, TIFFTAG_IMAGEWIDTH, uint32_t(width));
        TIFFSetField(tif_, TIFFTAG_IMAGELENGTH, uint32_t(height));
        TIFFSetField(tif_, TIFFTAG_SAMPLESPERPIXEL, uint16_t(nc));
        TIFFSetField(tif_, TIFFTAG_BITSPERSAMPLE, uint16_t(bits_));
        TIFFSetField(tif_, TIFFTAG_SAMPLEFORMAT,
                     bits_ == 32 ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT);
        TIFFSetField(tif_, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
        TIFFSetField(tif_, TIFFTAG_PHOTOMETRIC, nc >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK);
        TIFFSetField(tif_, TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
        // Strips of 16 rows: without it libtiff buffers the whole image as one strip.
        TIFFSetField(tif_, TIFFTAG_ROWSPERSTRIP, uint32_t(16));
        TIFFSetField(tif_, TIFFTAG_SOFTWARE, "reyes " REYES_VERSION_STRING);
        if (nc == 4 || nc == 2) {
            uint16_t extra = EXTRASAMPLE_ASSOCALPHA;
            TIFFSetField(tif_, TIFFTAG_EXTRASAMPLES, 1, &extra);
        }
        return true;
    }

    bool write(const FrameBuffer& band, std::string& error) override {
        const size_t nc = plan_.names.size(), bytesPer = size_t(bits_ / 8);
        const size_t rowBytes = size_t(width_) * nc * bytesPer;
        row_.resize(rowBytes);
        for (int y = band.y0(); y < band.y0() + band.height(); ++y) {
            const std::vector<float> values = gather(plan_, band, o_, 0, width_, y, y + 1);
            unsigned char* row = row_.data();
            for (int x = 0; x < width_; ++x)
                for (size_t c = 0; c < nc; ++c) {
                    size_t i = size_t(x) * nc + c;
                    size_t o2 = i * bytesPer;
                    float v = plan_.isColor[c] || plan_.names[c] == "A" || own_ || bits_ != 32
                                  ? quantize(values[i], q_, ditherNoise(x, y, int(c)))
                                  : values[i];
                    if (bits_ == 8)
                        row[o2] = (unsigned char)std::clamp(v, 0.0f, 255.0f);
                    else if (bits_ == 16) {
                        uint16_t s = uint16_t(std::clamp(v, 0.0f, 65535.0f));
                        std::memcpy(&row[o2], &s, 2);
                    } else
                        std::memcpy(&row[o2], &v, 4);
                }
            if (TIFFWriteScanline(tif_, row, uint32_t(y), 0) < 0) {
                error = "cannot write " + file_.temp;
                return false;
            }
        }
        return true;
    }

    bool finish(const ImageMetadata&, std::string& error) override {
        TIFFClose(tif_);
        tif_ = nullptr;
        return commit(error);
    }

  private:
    TIFF* tif_ = nullptr;
    Quantization q_;
    bool own_ = false;
    int bits_ = 8, width_ = 0;
    std::vector<unsigned char> row_;
};

class PngWriter final : public FileWriter {
  public:
    PngWriter(const OutputPlan& plan, const RenderOptions& o) : FileWriter(plan, o) {}
    ~PngWriter() override {
        if (png_) png_destroy_write_struct(&png_, info_ ? &info_ : nullptr);
        if (f_) std::fclose(f_);
    }

    bool open(int width, int height, std::string& error) {
        static std::mutex lock;  // one display transform, built once
        {
            std::lock_guard guard(lock);
            if (!transform_) transform_ = new DisplayTransform();
        }
        width_ = width;
        const size_t nc = plan_.names.size();
        alpha_ = nc == 4 || nc == 2;
        f_ = std::fopen(file_.temp.c_str(), "wb");
        if (!f_) {
            error = "cannot open " + file_.temp + " for writing";
            return false;
        }
        png_ = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
        info_ = png_ ? png_create_info_struct(png_) : nullptr;
        if (!png_ || !info_ || setjmp(png_jmpbuf(png_))) {
            error = "cannot write PNG " + file_.temp;
            return false;
        }
        png_init_io(png_, f_);
        png_set_IHDR(png_, info_, png_uint_32(width), png_uint_32(height), 8,
                     alpha_ ? PNG_COLOR_TYPE_RGBA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                     PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
        // zlib level 3: the default 6 took twice as long for a file 5% smaller (Sibenik
        // 1000x1000: 0.29 s more).
        png_set_compression_level(png_, 3);
        png_write_info(png_, info_);
        return true;
    }

    bool write(const FrameBuffer& band, std::string& error) override {
        const size_t nc = plan_.names.size();
        const int y0 = band.y0(), y1 = band.y0() + band.height();
        const std::vector<float> values = gather(plan_, band, o_, 0, width_, y0, y1);
        const size_t pixels = size_t(width_) * size_t(band.height());
        // Un-premultiply, transform colour to the display, 8-bit.
        rgb_.resize(pixels * 3);
        a_.assign(pixels, 1.0f);
        for (size_t i = 0; i < pixels; ++i) {
            float alphaV = alpha_ ? values[i * nc + nc - 1] : 1.0f;
            a_[i] = alphaV;
            for (int c = 0; c < 3; ++c) {
                float v = nc >= 3 ? values[i * nc + size_t(c)] : values[i * nc];
                rgb_[i * 3 + size_t(c)] = alpha_ && alphaV > 0 ? v / alphaV : v;
            }
        }
        transform_->apply(rgb_.data(), pixels);
        const size_t out = alpha_ ? 4 : 3;
        row_.resize(size_t(width_) * out);
        if (setjmp(png_jmpbuf(png_))) {
            error = "cannot write PNG " + file_.temp;
            return false;
        }
        for (int y = y0; y < y1; ++y) {
            for (int x = 0; x < width_; ++x) {
                size_t i = size_t(y - y0) * size_t(width_) + size_t(x);
                for (int c = 0; c < 3; ++c)
                    row_[size_t(x) * out + size_t(c)] = (unsigned char)std::clamp(
                        std::round(rgb_[i * 3 + size_t(c)] * 255.0f + 0.5f * ditherNoise(x, y, c)),
                        0.0f, 255.0f);
                if (alpha_)
                    row_[size_t(x) * out + 3] =
                        (unsigned char)std::clamp(std::round(a_[i] * 255.0f), 0.0f, 255.0f);
            }
            png_write_row(png_, row_.data());
        }
        return true;
    }

    bool finish(const ImageMetadata&, std::string& error) override {
        if (setjmp(png_jmpbuf(png_))) {
            error = "cannot write PNG " + file_.temp;
            return false;
        }
        png_write_end(png_, nullptr);
        png_destroy_write_struct(&png_, &info_);
        png_ = nullptr;
        info_ = nullptr;
        const bool closed = std::fclose(f_) == 0;
        f_ = nullptr;
        if (!closed) {
            error = "cannot write " + file_.temp;
            return false;
        }
        return commit(error);
    }

  private:
    static inline DisplayTransform* transform_ = nullptr;
    FILE* f_ = nullptr;
    png_structp png_ = nullptr;
    png_infop info_ = nullptr;
    bool alpha_ = false;
    int width_ = 0;
    std::vector<float> rgb_, a_;
    std::vector<unsigned char> row_;
};

class ZfileWriter final : public FileWriter {
  public:
    ZfileWriter(const OutputPlan& plan, const RenderOptions& o) : FileWriter(plan, o) {}
    ~ZfileWriter() override { f_.close(); }

    bool open(int width, int height, const ImageMetadata& meta, std::string& error) {
        // PRMan's zfile: magic, width, height (shorts), world-to-screen and world-to-camera
        // matrices (16 floats each, row vectors), then the depth of every pixel.
        for (size_t c = 0; c < plan_.names.size(); ++c)
            if (plan_.names[c] == "Z") z_ = plan_.source[c];
        if (z_ < 0 || width > 32767 || height > 32767) {
            error = "a zfile needs depth (mode \"z\") and at most 32767 x 32767 pixels";
            return false;
        }
        f_.open(file_.temp, std::ios::binary);
        // The "shadow" display writes a shadow map that shadow() reads as it is (PRMan's
        // multipass shadows need no MakeShadow): the zfile's layout with the shadow map's
        // magic (shading/texture.cpp's kShadowMagic, "rsm1").
        const bool shadowMap = plan_.display.type == "shadow";
        uint32_t magic = shadowMap ? 0x72736d31 : 0x2f0867ab;
        int16_t w = int16_t(width), h = int16_t(height);
        f_.write(reinterpret_cast<const char*>(&magic), 4);
        f_.write(reinterpret_cast<const char*>(&w), 2);
        f_.write(reinterpret_cast<const char*>(&h), 2);
        for (const Mat4* m : {&meta.worldToNDC, &meta.worldToCamera})
            for (int i = 0; i < 4; ++i)
                for (int j = 0; j < 4; ++j) {
                    float v = (*m)[i][j];
                    f_.write(reinterpret_cast<const char*>(&v), 4);
                }
        if (!f_) {
            error = "cannot write " + file_.temp;
            return false;
        }
        return true;
    }

    bool write(const FrameBuffer& band, std::string& error) override {
        for (int y = band.y0(); y < band.y0() + band.height(); ++y)
            for (int x = 0; x < band.width(); ++x) {
                float v = band.pixel(x, y)[z_];
                f_.write(reinterpret_cast<const char*>(&v), 4);
            }
        if (!f_) {
            error = "cannot write " + file_.temp;
            return false;
        }
        return true;
    }

    bool finish(const ImageMetadata&, std::string& error) override {
        f_.close();
        if (!f_) {
            error = "cannot write " + file_.temp;
            return false;
        }
        return commit(error);
    }

  private:
    std::ofstream f_;
    int z_ = -1;
};

}  // namespace

struct DisplayTransform::Impl {
    OCIO::ConstCPUProcessorRcPtr cpu;
};

DisplayTransform::DisplayTransform() : impl_(new Impl) {
    try {
        OCIO::ConstConfigRcPtr config;
        const char* env = std::getenv("OCIO");
        if (env && *env) {
            config = OCIO::Config::CreateFromEnv();
            description_ = std::string("$OCIO ") + env;
        } else {
            std::istringstream yaml(kShippedOcioConfig);
            config = OCIO::Config::CreateFromStream(yaml);
            description_ = "shipped sRGB config";
        }
        const char* display = config->getDefaultDisplay();
        const char* view = config->getDefaultView(display);
        auto t = OCIO::DisplayViewTransform::Create();
        t->setSrc(OCIO::ROLE_SCENE_LINEAR);
        t->setDisplay(display);
        t->setView(view);
        impl_->cpu = config->getProcessor(t)->getDefaultCPUProcessor();
        description_ += std::string(" (") + display + "/" + view + ")";
    } catch (const std::exception& e) {
        impl_->cpu = nullptr;
        description_ = std::string("sRGB curve (OpenColorIO failed: ") + e.what() + ")";
    }
}

DisplayTransform::~DisplayTransform() { delete impl_; }

void DisplayTransform::apply(float* rgb, size_t pixels) const {
    if (impl_->cpu) {
        // In strips on all cores (a CPU processor applies from any thread).
        constexpr size_t kStrip = 16384;
        parallel::forEach(0, (pixels + kStrip - 1) / kStrip, [&](size_t k) {
            const size_t first = k * kStrip, count = std::min(kStrip, pixels - first);
            OCIO::PackedImageDesc desc(rgb + 3 * first, long(count), 1, 3);
            impl_->cpu->apply(desc);
        });
        return;
    }
    for (size_t i = 0; i < pixels * 3; ++i) {
        float v = std::clamp(rgb[i], 0.0f, 1.0f);
        rgb[i] = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
    }
}

std::unique_ptr<ImageWriter> openImageWriter(const OutputPlan& plan, int width, int height,
                                             const RenderOptions& o, const ImageMetadata& meta,
                                             std::string& error) {
    if (!ensureFolder(plan.display.name, error)) return nullptr;
    const std::string& t = plan.display.type;
    if (t == "openexr" || t == "exr") {
        auto w = std::make_unique<ExrWriter>(plan, o);
        if (!w->open(width, height, meta, error)) return nullptr;
        return w;
    }
    if (t == "tiff" || t == "file") {
        auto w = std::make_unique<TiffWriter>(plan, o);
        if (!w->open(width, height, error)) return nullptr;
        return w;
    }
    if (t == "png") {
        auto w = std::make_unique<PngWriter>(plan, o);
        if (!w->open(width, height, error)) return nullptr;
        return w;
    }
    if (t == "zfile" || t == "shadow") {
        auto w = std::make_unique<ZfileWriter>(plan, o);
        if (!w->open(width, height, meta, error)) return nullptr;
        return w;
    }
    error = "unknown display type \"" + t + "\"";
    return nullptr;
}

bool writeOutput(const OutputPlan& plan, const FrameBuffer& fb, const RenderOptions& o,
                 const ImageMetadata& meta, std::string& error) {
    std::unique_ptr<ImageWriter> w = openImageWriter(plan, fb.width(), fb.height(), o, meta, error);
    return w && w->write(fb, error) && w->finish(meta, error);
}

}  // namespace reyes
