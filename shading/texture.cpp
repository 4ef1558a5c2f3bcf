#include "shading/texture.h"

#include <ImfArray.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfStringAttribute.h>
#include <ImfTiledInputFile.h>
#include <ImfTiledOutputFile.h>
#include <jpeglib.h>
#include <png.h>
#include <setjmp.h>
#include <tiffio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "util/diagnostics.h"

namespace reyes {

namespace fs = std::filesystem;

TextureWrap wrapNamed(const std::string& name) {
    if (name == "clamp") return TextureWrap::Clamp;
    if (name == "black") return TextureWrap::Black;
    return TextureWrap::Periodic;
}

namespace {

struct ShadeDir {
    float x, y, z;
};

const char* wrapName(TextureWrap w) {
    return w == TextureWrap::Clamp ? "clamp" : w == TextureWrap::Black ? "black" : "periodic";
}

// 8-bit pictures are sRGB-encoded: decoded to linear, as the renderer's colours are.
float srgbToLinear(uint8_t v) {
    float c = float(v) / 255.0f;
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

bool readPng(const std::string& path, TextureImage::Level& out, int& channels, bool srgb,
             std::string& why) {
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&image, path.c_str())) {
        why = image.message;
        return false;
    }
    channels = (image.format & PNG_FORMAT_FLAG_ALPHA) ? 4 : (image.format & PNG_FORMAT_FLAG_COLOR) ? 3 : 1;
    image.format = PNG_FORMAT_RGBA;
    std::vector<uint8_t> pixels(PNG_IMAGE_SIZE(image));
    if (!png_image_finish_read(&image, nullptr, pixels.data(), 0, nullptr)) {
        why = image.message;
        png_image_free(&image);
        return false;
    }
    out.width = int(image.width);
    out.height = int(image.height);
    out.rgba.resize(pixels.size());
    for (size_t i = 0; i < pixels.size(); ++i)
        out.rgba[i] = i % 4 == 3 || !srgb ? float(pixels[i]) / 255.0f : srgbToLinear(pixels[i]);
    return true;
}

bool readTiff(const std::string& path, TextureImage::Level& out, int& channels, bool srgb,
              std::string& why) {
    TIFFSetWarningHandler(nullptr);
    TIFF* tif = TIFFOpen(path.c_str(), "r");
    if (!tif) {
        why = "not a TIFF file";
        return false;
    }
    uint32_t w = 0, h = 0;
    uint16_t spp = 3;
    TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &w);
    TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &h);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
    std::vector<uint32_t> raster(size_t(w) * size_t(h));
    bool ok = w > 0 && h > 0 &&
              TIFFReadRGBAImageOriented(tif, w, h, raster.data(), ORIENTATION_TOPLEFT, 0);
    TIFFClose(tif);
    if (!ok) {
        why = "cannot decode the TIFF";
        return false;
    }
    channels = std::clamp(int(spp), 1, 4);
    out.width = int(w);
    out.height = int(h);
    out.rgba.resize(raster.size() * 4);
    for (size_t i = 0; i < raster.size(); ++i) {
        uint32_t p = raster[i];
        auto decode = [&](uint32_t v) {
            return srgb ? srgbToLinear(uint8_t(v)) : float(v) / 255.0f;
        };
        out.rgba[4 * i] = decode(TIFFGetR(p));
        out.rgba[4 * i + 1] = decode(TIFFGetG(p));
        out.rgba[4 * i + 2] = decode(TIFFGetB(p));
        out.rgba[4 * i + 3] = float(TIFFGetA(p)) / 255.0f;
    }
    return true;
}

// libjpeg reports fatal errors through error_exit: back to readJpeg with the message.
struct JpegError {
    jpeg_error_mgr mgr;
    jmp_buf back;
    char message[JMSG_LENGTH_MAX];
};

void jpegErrorExit(j_common_ptr cinfo) {
    auto* e = reinterpret_cast<JpegError*>(cinfo->err);
    (*cinfo->err->format_message)(cinfo, e->message);
    longjmp(e->back, 1);
}

// 8-bit JPEG pictures are display-referred like PNG: sRGB-decoded unless "linear".
bool readJpeg(const std::string& path, TextureImage::Level& out, int& channels, bool srgb,
              std::string& why) {
    FILE* file = std::fopen(path.c_str(), "rb");
    if (!file) {
        why = "cannot open it";
        return false;
    }
    jpeg_decompress_struct cinfo{};
    JpegError err{};
    cinfo.err = jpeg_std_error(&err.mgr);
    err.mgr.error_exit = jpegErrorExit;
    std::vector<uint8_t> row;
    if (setjmp(err.back)) {
        jpeg_destroy_decompress(&cinfo);
        std::fclose(file);
        why = err.message;
        return false;
    }
    jpeg_create_decompress(&cinfo);
    jpeg_stdio_src(&cinfo, file);
    jpeg_read_header(&cinfo, TRUE);
    cinfo.out_color_space = cinfo.num_components == 1 ? JCS_GRAYSCALE : JCS_RGB;
    jpeg_start_decompress(&cinfo);
    const int w = int(cinfo.output_width), h = int(cinfo.output_height);
    const int comps = cinfo.output_components;
    channels = comps == 1 ? 1 : 3;
    out.width = w;
    out.height = h;
    out.rgba.assign(size_t(w) * size_t(h) * 4, 1.0f);
    row.resize(size_t(w) * size_t(comps));
    while (cinfo.output_scanline < cinfo.output_height) {
        const size_t y = cinfo.output_scanline;
        JSAMPROW rows[1] = {row.data()};
        jpeg_read_scanlines(&cinfo, rows, 1);
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                uint8_t v = row[size_t(x) * size_t(comps) + size_t(comps == 1 ? 0 : c)];
                out.rgba[(y * size_t(w) + size_t(x)) * 4 + size_t(c)] =
                    srgb ? srgbToLinear(v) : float(v) / 255.0f;
            }
    }
    jpeg_finish_decompress(&cinfo);
    jpeg_destroy_decompress(&cinfo);
    std::fclose(file);
    return true;
}

// What a file holds, by its first bytes (texture files made by other tools are named .tex,
// .tx, .tdl, .mip whatever they hold).
enum class PictureKind { Unknown, Exr, Tiff, Png, Jpeg };

PictureKind pictureKind(const std::string& path) {
    unsigned char m[4] = {0, 0, 0, 0};
    std::ifstream f(path, std::ios::binary);
    f.read(reinterpret_cast<char*>(m), 4);
    if (f.gcount() < 4) return PictureKind::Unknown;
    if (m[0] == 0x76 && m[1] == 0x2f && m[2] == 0x31 && m[3] == 0x01) return PictureKind::Exr;
    if ((m[0] == 'I' && m[1] == 'I' && m[2] == 42 && m[3] == 0) ||
        (m[0] == 'M' && m[1] == 'M' && m[2] == 0 && m[3] == 42))
        return PictureKind::Tiff;
    if (m[0] == 0x89 && m[1] == 'P' && m[2] == 'N' && m[3] == 'G') return PictureKind::Png;
    if (m[0] == 0xff && m[1] == 0xd8 && m[2] == 0xff) return PictureKind::Jpeg;
    return PictureKind::Unknown;
}

// Reads R, G, B, A (or Y) of an image into RGBA floats; grey images fill R = G = B. OpenEXR
// pictures are taken as they are (scene-linear). 8-bit pictures follow `colorspace`: "srgb"
// decodes them, "linear" takes them as they are; by default PNG (display-referred by
// convention) is sRGB and TIFF (what RenderMan's "tiff" display writes) linear.
bool readImage(const std::string& path, TextureImage::Level& out, int& channels,
               std::string& why, const std::string& colorspace = {}) {
    switch (pictureKind(path)) {
        case PictureKind::Png: return readPng(path, out, channels, colorspace != "linear", why);
        case PictureKind::Tiff: return readTiff(path, out, channels, colorspace == "srgb", why);
        case PictureKind::Jpeg: return readJpeg(path, out, channels, colorspace != "linear", why);
        default: break;
    }
    try {
        Imf::InputFile in(path.c_str());
        const Imf::Header& h = in.header();
        Imath::Box2i dw = h.dataWindow();
        int w = dw.max.x - dw.min.x + 1, ht = dw.max.y - dw.min.y + 1;
        out.width = w;
        out.height = ht;
        out.rgba.assign(size_t(w) * size_t(ht) * 4, 0.0f);
        const Imf::ChannelList& ch = h.channels();
        const bool grey = ch.findChannel("Y") && !ch.findChannel("R");
        channels = grey ? 1 : ch.findChannel("A") ? 4 : 3;
        Imf::FrameBuffer fb;
        char* base = reinterpret_cast<char*>(out.rgba.data()) -
                     (size_t(dw.min.x) + size_t(dw.min.y) * size_t(w)) * 4 * sizeof(float);
        const size_t xs = 4 * sizeof(float), ys = xs * size_t(w);
        if (grey) {
            fb.insert("Y", Imf::Slice(Imf::FLOAT, base, xs, ys, 1, 1, 0.0));
        } else {
            fb.insert("R", Imf::Slice(Imf::FLOAT, base, xs, ys, 1, 1, 0.0));
            fb.insert("G", Imf::Slice(Imf::FLOAT, base + sizeof(float), xs, ys, 1, 1, 0.0));
            fb.insert("B", Imf::Slice(Imf::FLOAT, base + 2 * sizeof(float), xs, ys, 1, 1, 0.0));
        }
        fb.insert("A", Imf::Slice(Imf::FLOAT, base + 3 * sizeof(float), xs, ys, 1, 1, 1.0));
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);
        if (grey)
            for (size_t i = 0; i < out.rgba.size(); i += 4) out.rgba[i + 1] = out.rgba[i + 2] = out.rgba[i];
        return true;
    } catch (const std::exception& e) {
        why = e.what();
        return false;
    }
}

// The next mip level: each texel the mean of the (up to) 2x2 it covers.
TextureImage::Level halve(const TextureImage::Level& a) {
    TextureImage::Level b;
    b.width = std::max(1, a.width / 2);
    b.height = std::max(1, a.height / 2);
    b.rgba.assign(size_t(b.width) * size_t(b.height) * 4, 0.0f);
    for (int y = 0; y < b.height; ++y)
        for (int x = 0; x < b.width; ++x) {
            float sum[4] = {0, 0, 0, 0};
            int count = 0;
            for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx) {
                    int sx = std::min(a.width - 1, 2 * x + dx), sy = std::min(a.height - 1, 2 * y + dy);
                    const float* p = &a.rgba[(size_t(sy) * size_t(a.width) + size_t(sx)) * 4];
                    for (int c = 0; c < 4; ++c) sum[c] += p[c];
                    ++count;
                }
            float* q = &b.rgba[(size_t(y) * size_t(b.width) + size_t(x)) * 4];
            for (int c = 0; c < 4; ++c) q[c] = sum[c] / float(count);
        }
    return b;
}

}  // namespace

void TextureImage::buildMipLevels() {
    if (levels.empty()) return;
    levels.resize(1);
    while (levels.back().width > 1 || levels.back().height > 1) levels.push_back(halve(levels.back()));
}

namespace {
bool writeTexture(TextureImage& img, const std::string& output, TextureWrap swrap,
                  TextureWrap twrap, std::string& why);
}

bool makeTexture(const std::string& input, const std::string& output, TextureWrap swrap,
                 TextureWrap twrap, std::string& why, const std::string& colorspace) {
    TextureImage img;
    img.levels.emplace_back();
    if (!readImage(input, img.levels[0], img.channels, why, colorspace)) return false;
    return writeTexture(img, output, swrap, twrap, why);
}

bool makeCubeEnvironment(const std::string faces[6], const std::string& output, std::string& why) {
    // Faces px nx py ny pz nz, each as a 90-degree camera at the centre sees it, looking down
    // its axis (RenderMan's left-handed camera: x right, y up): right and up of each face.
    const ShadeDir right[6] = {{0, 0, -1}, {0, 0, 1}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {-1, 0, 0}};
    const ShadeDir up[6] = {{0, 1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}, {0, 1, 0}, {0, 1, 0}};
    const ShadeDir forward[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    TextureImage::Level face[6];
    int channels = 3;
    for (int f = 0; f < 6; ++f)
        if (!readImage(faces[f], face[f], channels, why)) {
            why = faces[f] + ": " + why;
            return false;
        }
    // Resampled into a lat-long map (+y up; s around from -z, t from the top), the layout
    // environment() reads.
    const int size = std::max(1, face[4].width);
    TextureImage img;
    img.channels = channels;
    img.levels.emplace_back();
    TextureImage::Level& ll = img.levels[0];
    ll.width = 4 * size;
    ll.height = 2 * size;
    ll.rgba.assign(size_t(ll.width) * size_t(ll.height) * 4, 0.0f);
    const float pi = 3.14159265358979f;
    for (int j = 0; j < ll.height; ++j)
        for (int i = 0; i < ll.width; ++i) {
            float phi = ((float(i) + 0.5f) / float(ll.width) - 0.5f) * 2 * pi;
            float theta = (float(j) + 0.5f) / float(ll.height) * pi;
            float d[3] = {std::sin(theta) * std::sin(phi), std::cos(theta),
                          -std::sin(theta) * std::cos(phi)};
            int f = 0;
            float best = -1;
            for (int k = 0; k < 6; ++k) {
                float dot = d[0] * forward[k].x + d[1] * forward[k].y + d[2] * forward[k].z;
                if (dot > best) {
                    best = dot;
                    f = k;
                }
            }
            float sc = (d[0] * right[f].x + d[1] * right[f].y + d[2] * right[f].z) / best;
            float tc = (d[0] * up[f].x + d[1] * up[f].y + d[2] * up[f].z) / best;
            float out[4];
            bilinearTexel(face[f], TextureWrap::Clamp, TextureWrap::Clamp, (sc + 1) / 2, (1 - tc) / 2, out);
            std::copy(out, out + 4, &ll.rgba[(size_t(j) * size_t(ll.width) + size_t(i)) * 4]);
        }
    return writeTexture(img, output, TextureWrap::Periodic, TextureWrap::Clamp, why);
}

namespace {

bool writeTexture(TextureImage& img, const std::string& output, TextureWrap swrap,
                  TextureWrap twrap, std::string& why) {
    img.buildMipLevels();
    try {
        const TextureImage::Level& l0 = img.levels[0];
        Imf::Header h(l0.width, l0.height);
        h.channels().insert("R", Imf::Channel(Imf::FLOAT));
        h.channels().insert("G", Imf::Channel(Imf::FLOAT));
        h.channels().insert("B", Imf::Channel(Imf::FLOAT));
        h.channels().insert("A", Imf::Channel(Imf::FLOAT));
        h.setTileDescription(Imf::TileDescription(64, 64, Imf::MIPMAP_LEVELS, Imf::ROUND_DOWN));
        h.insert("wrapmodes", Imf::StringAttribute(std::string(wrapName(swrap)) + "," + wrapName(twrap)));
        h.insert("reyes:channels", Imf::StringAttribute(std::to_string(img.channels)));
        // Written beside, then renamed: an interrupted MakeTexture leaves no broken file.
        std::string temp = output + ".tmp";
        {
            Imf::TiledOutputFile out(temp.c_str(), h);
            for (int level = 0; level < out.numLevels() && size_t(level) < img.levels.size(); ++level) {
                const TextureImage::Level& l = img.levels[size_t(level)];
                Imf::FrameBuffer fb;
                char* base = reinterpret_cast<char*>(const_cast<float*>(l.rgba.data()));
                const size_t xs = 4 * sizeof(float), ys = xs * size_t(l.width);
                const char* names[4] = {"R", "G", "B", "A"};
                for (int c = 0; c < 4; ++c)
                    fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + size_t(c) * sizeof(float), xs, ys));
                out.setFrameBuffer(fb);
                out.writeTiles(0, out.numXTiles(level) - 1, 0, out.numYTiles(level) - 1, level);
            }
        }
        fs::rename(temp, output);
        return true;
    } catch (const std::exception& e) {
        why = e.what();
        return false;
    }
}

}  // namespace

std::string TextureCache::find(const std::string& name) const {
    std::error_code ec;
    if (fs::path(name).is_absolute()) return fs::is_regular_file(name, ec) ? name : std::string();
    // Relative names, "maps/wood.tex" too, from each folder of the path in turn.
    for (size_t a = 0; a <= searchPath_.size();) {
        size_t e = std::min(searchPath_.find(':', a), searchPath_.size());
        std::string d = searchPath_.substr(a, e - a);
        a = e + 1;
        if (d == "@") continue;  // no shipped textures
        fs::path candidate = fs::path(d.empty() ? "." : d) / name;
        if (fs::is_regular_file(candidate, ec)) return candidate.string();
    }
    // A name with folders is also taken as it is, from the working directory.
    if (name.find('/') != std::string::npos && fs::is_regular_file(name, ec)) return name;
    return {};
}

// A texture that is not our tiled mip-mapped OpenEXR: a plain picture or another tool's
// texture (txmake, teqser and mkmip write tiled, mip-mapped TIFF): its full-resolution image,
// mip-mapped here as MakeTexture would (periodic wrap, RenderMan's default). Plain pictures
// get a warning, since mip-mapping them costs each frame that loads them.
namespace {
std::shared_ptr<TextureImage> loadPicture(const std::string& path, std::string& reason) {
    auto img = std::make_shared<TextureImage>();
    img->levels.emplace_back();
    std::string why;
    const PictureKind kind = pictureKind(path);
    if (kind == PictureKind::Unknown || !readImage(path, img->levels[0], img->channels, why)) {
        if (kind != PictureKind::Unknown) reason = "cannot be read (" + why + ")";
        return nullptr;
    }
    bool mipmapped = false;
    if (kind == PictureKind::Tiff) {
        TIFFSetWarningHandler(nullptr);
        if (TIFF* tif = TIFFOpen(path.c_str(), "r")) {
            mipmapped = TIFFNumberOfDirectories(tif) > 1;
            TIFFClose(tif);
        }
    }
    if (!mipmapped)
        runtimeWarning(SourceLoc{}, "texture \"" + path +
                                        "\" is a plain picture, not a texture file; mip-mapped as "
                                        "it loads (MakeTexture does it once)");
    img->buildMipLevels();
    return img;
}
}  // namespace

std::shared_ptr<const TextureImage> TextureCache::get(const std::string& name, std::string* why) {
    std::lock_guard lock(mutex_);
    auto it = loaded_.find(name);
    if (it != loaded_.end()) return it->second;
    std::shared_ptr<TextureImage> img;
    std::string path = find(name), reason = "not found on the texture search path \"" + searchPath_ + "\"";
    if (!path.empty()) {
        try {
            Imf::TiledInputFile in(path.c_str());
            img = std::make_shared<TextureImage>();
            if (auto* wm = in.header().findTypedAttribute<Imf::StringAttribute>("wrapmodes")) {
                const std::string& v = wm->value();
                size_t comma = v.find(',');
                img->swrap = wrapNamed(v.substr(0, comma));
                img->twrap = wrapNamed(comma == std::string::npos ? v : v.substr(comma + 1));
            }
            if (auto* ch = in.header().findTypedAttribute<Imf::StringAttribute>("reyes:channels"))
                img->channels = std::clamp(std::atoi(ch->value().c_str()), 1, 4);
            for (int level = 0; level < in.numLevels(); ++level) {
                TextureImage::Level l;
                Imath::Box2i dw = in.dataWindowForLevel(level);
                l.width = dw.max.x - dw.min.x + 1;
                l.height = dw.max.y - dw.min.y + 1;
                l.rgba.assign(size_t(l.width) * size_t(l.height) * 4, 0.0f);
                Imf::FrameBuffer fb;
                char* base = reinterpret_cast<char*>(l.rgba.data()) -
                             (size_t(dw.min.x) + size_t(dw.min.y) * size_t(l.width)) * 4 * sizeof(float);
                const size_t xs = 4 * sizeof(float), ys = xs * size_t(l.width);
                const char* names[4] = {"R", "G", "B", "A"};
                for (int c = 0; c < 4; ++c)
                    fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + size_t(c) * sizeof(float), xs,
                                                   ys, 1, 1, c == 3 ? 1.0 : 0.0));
                in.setFrameBuffer(fb);
                in.readTiles(0, in.numXTiles(level) - 1, 0, in.numYTiles(level) - 1, level);
                img->levels.push_back(std::move(l));
            }
        } catch (const std::exception& e) {
            img.reset();
            reason = std::string("cannot be read as a tiled texture (") + e.what() +
                     "); make it with MakeTexture";
        }
        if (!img) img = loadPicture(path, reason);
    }
    if (!img && why) *why = reason;
    loaded_[name] = img;
    return img;
}

}  // namespace reyes

namespace reyes {

namespace {

constexpr uint32_t kZfileMagic = 0x2f0867ab;
constexpr uint32_t kShadowMagic = 0x72736d31;  // "rsm1": reyes shadow map

bool readZfile(const std::string& path, ShadowMap& m, uint32_t wantMagic, std::string& why) {
    std::ifstream f(path, std::ios::binary);
    if (!f) {
        why = "cannot open it";
        return false;
    }
    uint32_t magic = 0;
    int16_t w = 0, h = 0;
    f.read(reinterpret_cast<char*>(&magic), 4);
    f.read(reinterpret_cast<char*>(&w), 2);
    f.read(reinterpret_cast<char*>(&h), 2);
    // Either magic either way: shadow() reads a zfile display's output without MakeShadow,
    // MakeShadow takes a "shadow" display's map; the layout is the same.
    const bool accepted = magic == kZfileMagic || magic == kShadowMagic;
    if (!f || !accepted || w <= 0 || h <= 0) {
        why = wantMagic == kZfileMagic ? "not a zfile" : "not a shadow map (make it with MakeShadow)";
        return false;
    }
    m.width = w;
    m.height = h;
    f.read(reinterpret_cast<char*>(m.worldToNDC), sizeof m.worldToNDC);
    f.read(reinterpret_cast<char*>(m.worldToCamera), sizeof m.worldToCamera);
    m.depth.resize(size_t(w) * size_t(h));
    f.read(reinterpret_cast<char*>(m.depth.data()), std::streamsize(m.depth.size() * sizeof(float)));
    if (!f) {
        why = "it is cut short";
        return false;
    }
    return true;
}

// p' = M p for a column-major 4x4.
void apply(const float* M, const float p[3], float out[4]) {
    for (int r = 0; r < 4; ++r)
        out[r] = M[0 * 4 + r] * p[0] + M[1 * 4 + r] * p[1] + M[2 * 4 + r] * p[2] + M[3 * 4 + r];
}

}  // namespace

bool makeShadow(const std::string& zfile, const std::string& output, std::string& why) {
    ShadowMap m;
    if (!readZfile(zfile, m, kZfileMagic, why)) return false;
    // The zfile's layout with our own magic: depths as they are, the matrices beside them.
    std::string temp = output + ".tmp";
    std::ofstream f(temp, std::ios::binary);
    int16_t w = int16_t(m.width), h = int16_t(m.height);
    f.write(reinterpret_cast<const char*>(&kShadowMagic), 4);
    f.write(reinterpret_cast<const char*>(&w), 2);
    f.write(reinterpret_cast<const char*>(&h), 2);
    f.write(reinterpret_cast<const char*>(m.worldToNDC), sizeof m.worldToNDC);
    f.write(reinterpret_cast<const char*>(m.worldToCamera), sizeof m.worldToCamera);
    f.write(reinterpret_cast<const char*>(m.depth.data()), std::streamsize(m.depth.size() * sizeof(float)));
    f.close();
    std::error_code ec;
    if (!f) {
        fs::remove(temp, ec);
        why = "cannot write " + temp;
        return false;
    }
    fs::rename(temp, output, ec);
    if (ec) {
        why = ec.message();
        return false;
    }
    return true;
}

float ShadowMap::occlusion(const float world[3], float footprint, int samples, float bias) const {
    float ndc[4], cam[4];
    apply(worldToNDC, world, ndc);
    apply(worldToCamera, world, cam);
    if (ndc[3] <= 0 || cam[2] <= 0) return 0;  // behind the light: not in its view
    float x = ndc[0] / ndc[3], y = ndc[1] / ndc[3];
    // Percentage-closer filtering: a grid of samples over the footprint (at least a texel),
    // each depth compared, not averaged.
    int k = std::max(1, int(std::lround(std::sqrt(float(std::max(1, samples))))));
    float wx = std::max(footprint, 1.0f / float(width)), wy = std::max(footprint, 1.0f / float(height));
    int occluded = 0, total = 0;
    for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
            float sx = x + wx * ((float(i) + 0.5f) / float(k) - 0.5f);
            float sy = y + wy * ((float(j) + 0.5f) / float(k) - 0.5f);
            int px = int(std::floor(sx * float(width))), py = int(std::floor(sy * float(height)));
            ++total;
            if (px < 0 || py < 0 || px >= width || py >= height) continue;  // outside: lit
            if (depth[size_t(py) * size_t(width) + size_t(px)] < cam[2] - bias) ++occluded;
        }
    return total ? float(occluded) / float(total) : 0.0f;
}

std::shared_ptr<const ShadowMap> TextureCache::shadow(const std::string& name, std::string* why) {
    std::lock_guard lock(mutex_);
    auto it = shadows_.find(name);
    if (it != shadows_.end()) return it->second;
    std::string path = find(name), reason = "not found on the texture search path";
    std::shared_ptr<ShadowMap> m;
    if (!path.empty()) {
        m = std::make_shared<ShadowMap>();
        if (!readZfile(path, *m, kShadowMagic, reason)) m.reset();
    }
    if (!m && why) *why = reason;
    shadows_[name] = m;
    return m;
}

}  // namespace reyes
