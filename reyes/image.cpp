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

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "reyes/ocio_config.h"  // kShippedOcioConfig, generated from ocio_config.ocio
#include "util/hash.h"
#include "util/parallel.h"

namespace reyes {

namespace OCIO = OCIO_NAMESPACE;
namespace fs = std::filesystem;

FrameBuffer::FrameBuffer(int w, int h, std::vector<std::string> channels)
    : width_(w), height_(h), names_(std::move(channels)),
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
    explicit AtomicFile(const std::string& p)
        : path(p), temp(p + ".tmp" + std::to_string(getpid())) {}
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

bool writeExr(const OutputPlan& plan, const FrameBuffer& fb, const RenderOptions& o,
              const ImageMetadata& meta, std::string& error) {
    const DisplaySpec& d = plan.display;
    int x0 = meta.cropX0, x1 = meta.cropX1, y0 = meta.cropY0, y1 = meta.cropY1;
    if (x1 <= x0 || y1 <= y0) {
        error = "the crop window is empty";
        return false;
    }
    std::string comp = d.params.getString("exrcompression", d.params.getString("compression", "zip"));
    bool okComp;
    Imf::Compression compression = exrCompression(comp, okComp);
    if (!okComp) {
        error = "unknown EXR compression \"" + comp + "\"";
        return false;
    }
    std::string pixelType = d.params.getString("exrpixeltype", "");
    Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(fb.width() - 1, fb.height() - 1));
    Imath::Box2i data(Imath::V2i(x0, y0), Imath::V2i(x1 - 1, y1 - 1));
    Imf::Header header(display, data);
    header.compression() = compression;
    Imf::addWorldToCamera(header, toImath(meta.worldToCamera));
    Imf::addWorldToNDC(header, toImath(meta.worldToNDC));
    header.insert("software", Imf::StringAttribute("reyes " REYES_VERSION_STRING));
    header.insert("renderTime", Imf::FloatAttribute(float(meta.renderSeconds)));
    header.insert("frame", Imf::IntAttribute(meta.frame));
    std::vector<float> values = gather(plan, fb, o, x0, x1, y0, y1);
    size_t nc = plan.names.size();
    size_t w = size_t(x1 - x0);
    std::vector<std::vector<half>> halves(nc);
    Imf::FrameBuffer frame;
    for (size_t c = 0; c < nc; ++c) {
        // Depth and data are float; colours half unless asked otherwise.
        bool isFloat = pixelType == "float" || (pixelType != "half" && !plan.isColor[c] &&
                                                plan.names[c] != "A");
        Imf::PixelType type = isFloat ? Imf::FLOAT : Imf::HALF;
        header.channels().insert(plan.names[c], Imf::Channel(type));
        if (isFloat) {
            // Offset so that the slice addresses pixel (x0, y0) at the start of `values`.
            char* base = reinterpret_cast<char*>(values.data() + c) -
                         (ptrdiff_t(y0) * ptrdiff_t(w) + x0) * ptrdiff_t(nc * sizeof(float));
            frame.insert(plan.names[c], Imf::Slice(Imf::FLOAT, base, nc * sizeof(float),
                                                   nc * sizeof(float) * w));
        } else {
            std::vector<half>& h = halves[c];
            h.resize(values.size() / nc);
            for (size_t i = 0; i < h.size(); ++i) h[i] = half(values[i * nc + c]);
            char* base = reinterpret_cast<char*>(h.data()) -
                         (ptrdiff_t(y0) * ptrdiff_t(w) + x0) * ptrdiff_t(sizeof(half));
            frame.insert(plan.names[c], Imf::Slice(Imf::HALF, base, sizeof(half), sizeof(half) * w));
        }
    }
    AtomicFile file(d.name);
    try {
        // Compression in OpenEXR's own threads (line blocks written in order: the same file).
        const int threads = encoderThreads(meta.threads);
        Imf::OutputFile out(file.temp.c_str(), header, threads);
        out.setFrameBuffer(frame);
        out.writePixels(y1 - y0);
    } catch (const std::exception& e) {
        file.abandon();
        error = e.what();
        return false;
    }
    return file.commit(error);
}

bool writeTiff(const OutputPlan& plan, const FrameBuffer& fb, const RenderOptions& o,
               const ImageMetadata& meta, std::string& error) {
    // The whole image; 8 or 16 bits as Quantize says ("one" 255 or 65535), float for one = 0.
    // A Display's own "quantize" [zero one min max] (PRMan's, Aqsis's) applies to all its
    // channels, AOVs too (a normal as [128 255 0 255]); without it AOVs are written as they are
    // where the file holds floats, else quantized like colour.
    Quantization q = o.colorQuantize;
    bool own = false;
    if (auto it = o.channelQuantize.find(plan.display.mode); it != o.channelQuantize.end()) {
        q = it->second;
        own = true;
    }
    if (const Param* p = plan.display.params.find("quantize")) {
        std::vector<float> v;
        if (p->isFloat()) v = p->floats;
        else if (p->isInt()) v.assign(p->ints.begin(), p->ints.end());
        if (v.size() == 4) {
            q.zero = int(v[0]);
            q.one = int(v[1]);
            q.min = int(v[2]);
            q.max = int(v[3]);
            own = true;
        }
    }
    int bits = q.one == 0 ? 32 : q.one > 255 ? 16 : 8;
    size_t nc = plan.names.size();
    AtomicFile file(plan.display.name);
    TIFF* tif = TIFFOpen(file.temp.c_str(), "w");
    if (!tif) {
        error = "cannot open " + file.temp + " for writing";
        return false;
    }
    TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, uint32_t(fb.width()));
    TIFFSetField(tif, TIFFTAG_IMAGELENGTH, uint32_t(fb.height()));
    TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, uint16_t(nc));
    TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, uint16_t(bits));
    TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, bits == 32 ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT);
    TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, nc >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK);
    TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
    TIFFSetField(tif, TIFFTAG_SOFTWARE, "reyes " REYES_VERSION_STRING);
    if (nc == 4 || nc == 2) {
        uint16_t extra = EXTRASAMPLE_ASSOCALPHA;
        TIFFSetField(tif, TIFFTAG_EXTRASAMPLES, 1, &extra);
    }
    // The rows quantized in parallel (each from its own gathered floats: no float copy of
    // the whole image), then written in order.
    const size_t bytesPer = size_t(bits / 8), rowBytes = size_t(fb.width()) * nc * bytesPer;
    std::vector<unsigned char> image(rowBytes * size_t(fb.height()));
    parallel::forEach(0, size_t(fb.height()), [&](size_t yy) {
        const int y = int(yy);
        const std::vector<float> values = gather(plan, fb, o, 0, fb.width(), y, y + 1);
        unsigned char* row = &image[yy * rowBytes];
        for (int x = 0; x < fb.width(); ++x) {
            for (size_t c = 0; c < nc; ++c) {
                size_t i = size_t(x) * nc + c;
                size_t o2 = (size_t(x) * nc + c) * bytesPer;
                float v = plan.isColor[c] || plan.names[c] == "A" || own || bits != 32
                              ? quantize(values[i], q, ditherNoise(x, y, int(c)))
                              : values[i];
                if (bits == 8)
                    row[o2] = (unsigned char)std::clamp(v, 0.0f, 255.0f);
                else if (bits == 16) {
                    uint16_t s = uint16_t(std::clamp(v, 0.0f, 65535.0f));
                    std::memcpy(&row[o2], &s, 2);
                } else
                    std::memcpy(&row[o2], &v, 4);
            }
        }
    });
    bool ok = true;
    for (int y = 0; y < fb.height() && ok; ++y)
        ok = TIFFWriteScanline(tif, &image[size_t(y) * rowBytes], uint32_t(y), 0) >= 0;
    TIFFClose(tif);
    (void)meta;
    if (!ok) {
        file.abandon();
        error = "cannot write " + file.temp;
        return false;
    }
    return file.commit(error);
}

bool writePng(const OutputPlan& plan, const FrameBuffer& fb, const RenderOptions& o,
              std::string& error) {
    static std::mutex lock;  // one display transform, built once
    static DisplayTransform* transform = nullptr;
    {
        std::lock_guard guard(lock);
        if (!transform) transform = new DisplayTransform();
    }
    size_t nc = plan.names.size();
    bool alpha = nc == 4 || nc == 2;
    std::vector<float> values = gather(plan, fb, o, 0, fb.width(), 0, fb.height());
    size_t pixels = size_t(fb.width()) * size_t(fb.height());
    // Un-premultiply, transform colour to the display, 8-bit.
    std::vector<float> rgb(pixels * 3);
    std::vector<float> a(pixels, 1.0f);
    for (size_t i = 0; i < pixels; ++i) {
        float alphaV = alpha ? values[i * nc + nc - 1] : 1.0f;
        a[i] = alphaV;
        for (int c = 0; c < 3; ++c) {
            float v = nc >= 3 ? values[i * nc + size_t(c)] : values[i * nc];
            rgb[i * 3 + size_t(c)] = alpha && alphaV > 0 ? v / alphaV : v;
        }
    }
    transform->apply(rgb.data(), pixels);
    AtomicFile file(plan.display.name);
    FILE* f = std::fopen(file.temp.c_str(), "wb");
    if (!f) {
        error = "cannot open " + file.temp + " for writing";
        return false;
    }
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
        if (png) png_destroy_write_struct(&png, info ? &info : nullptr);
        std::fclose(f);
        file.abandon();
        error = "cannot write PNG " + file.temp;
        return false;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, png_uint_32(fb.width()), png_uint_32(fb.height()), 8,
                 alpha ? PNG_COLOR_TYPE_RGBA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    // zlib level 3: the default 6 took twice as long for a file 5% smaller (Sibenik
    // 1000x1000: 0.29 s more).
    png_set_compression_level(png, 3);
    png_write_info(png, info);
    size_t out = alpha ? 4 : 3;
    std::vector<unsigned char> row(size_t(fb.width()) * out);
    for (int y = 0; y < fb.height(); ++y) {
        for (int x = 0; x < fb.width(); ++x) {
            size_t i = size_t(y) * size_t(fb.width()) + size_t(x);
            for (int c = 0; c < 3; ++c)
                row[size_t(x) * out + size_t(c)] = (unsigned char)std::clamp(
                    std::round(rgb[i * 3 + size_t(c)] * 255.0f + 0.5f * ditherNoise(x, y, c)), 0.0f, 255.0f);
            if (alpha)
                row[size_t(x) * out + 3] = (unsigned char)std::clamp(std::round(a[i] * 255.0f), 0.0f, 255.0f);
        }
        png_write_row(png, row.data());
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    bool closed = std::fclose(f) == 0;
    if (!closed) {
        file.abandon();
        error = "cannot write " + file.temp;
        return false;
    }
    return file.commit(error);
}

bool writeZfile(const OutputPlan& plan, const FrameBuffer& fb, const ImageMetadata& meta,
                std::string& error) {
    // PRMan's zfile: magic, width, height (shorts), world-to-screen and world-to-camera
    // matrices (16 floats each, row vectors), then the depth of every pixel.
    int z = -1;
    for (size_t c = 0; c < plan.names.size(); ++c)
        if (plan.names[c] == "Z") z = plan.source[c];
    if (z < 0 || fb.width() > 32767 || fb.height() > 32767) {
        error = "a zfile needs depth (mode \"z\") and at most 32767 x 32767 pixels";
        return false;
    }
    AtomicFile file(plan.display.name);
    std::ofstream f(file.temp, std::ios::binary);
    // The "shadow" display writes a shadow map that shadow() reads as it is (PRMan's
    // multipass shadows need no MakeShadow): the zfile's layout with the shadow map's magic
    // (shading/texture.cpp's kShadowMagic, "rsm1").
    const bool shadowMap = plan.display.type == "shadow";
    uint32_t magic = shadowMap ? 0x72736d31 : 0x2f0867ab;
    int16_t w = int16_t(fb.width()), h = int16_t(fb.height());
    f.write(reinterpret_cast<const char*>(&magic), 4);
    f.write(reinterpret_cast<const char*>(&w), 2);
    f.write(reinterpret_cast<const char*>(&h), 2);
    for (const Mat4* m : {&meta.worldToNDC, &meta.worldToCamera})
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) {
                float v = (*m)[i][j];
                f.write(reinterpret_cast<const char*>(&v), 4);
            }
    for (int y = 0; y < fb.height(); ++y)
        for (int x = 0; x < fb.width(); ++x) {
            float v = fb.pixel(x, y)[z];
            f.write(reinterpret_cast<const char*>(&v), 4);
        }
    f.close();
    if (!f) {
        file.abandon();
        error = "cannot write " + file.temp;
        return false;
    }
    return file.commit(error);
}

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

bool writeOutput(const OutputPlan& plan, const FrameBuffer& fb, const RenderOptions& o,
                 const ImageMetadata& meta, std::string& error) {
    if (!ensureFolder(plan.display.name, error)) return false;
    const std::string& t = plan.display.type;
    if (t == "openexr" || t == "exr") return writeExr(plan, fb, o, meta, error);
    if (t == "tiff" || t == "file") return writeTiff(plan, fb, o, meta, error);
    if (t == "png") return writePng(plan, fb, o, error);
    if (t == "zfile" || t == "shadow") return writeZfile(plan, fb, meta, error);
    error = "unknown display type \"" + t + "\"";
    return false;
}

}  // namespace reyes
