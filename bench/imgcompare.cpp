// imgcompare: how far our picture is from another renderer's, as a viewer would see them.
//   imgcompare [--side-by-side OUT.png] OURS REFERENCE
// Reads two images (TIFF of 8 or 16 bits or 32-bit float, PNG of 8 or 16 bits, OpenEXR; grey,
// grey+alpha, RGB or RGBA; the format is found from the file's first bytes) and prints one line
//   rmse8 E  relrmse R  size WxH
// E: the RMS difference over R, G and B of both pictures in 8-bit values, divided by 255 (0..1).
// R: the RMS difference over R, G and B relative to the reference's mean R, G, B (in 8-bit
//    values when either picture has integer samples, else on the float values).
// Float pictures (EXR, float TIFF) are linear: they are quantised the way a RenderMan TIFF
// display with the default Quantize "rgba" 255 0 255 writes them, clamp(round(255 v)), no gamma
// (what Aqsis's "file"/"tiff" display and our own writeTiff do); 16-bit ones to round(255 v).
// PNG samples are taken as they are stored (already display-encoded). Colour is compared as
// stored (premultiplied where there is alpha); alpha itself is not compared. Grey pictures count
// as R = G = B.
// --side-by-side writes an 8-bit RGB PNG: OURS | REFERENCE | |difference| x 4.
// --exact asks whether the two are the same pixels, bit for bit (every channel of an OpenEXR
// file, AOVs included, at its stored precision; the samples of other formats): it prints
// "identical" or how many values differ and by how much at most, and exits 0 or 4.
// Exit status: 0 compared, 1 a picture could not be read or written, 2 bad command line,
// 3 the pictures differ in size.
#include <ImfArray.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfInputFile.h>
#include <ImfRgbaFile.h>
#include <png.h>
#include <tiffio.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {

// A picture as floats, `nc` interleaved channels a pixel (1 grey, 2 grey+alpha, 3 RGB, 4 RGBA).
struct Picture {
    int w = 0, h = 0, nc = 0;
    bool integer = false;  // samples were 8- or 16-bit integers (else float)
    std::vector<float> px;
};

// The picture's R, G, B as 8-bit values (0..255), three a pixel.
std::vector<float> rgb8(const Picture& p) {
    std::vector<float> out(size_t(p.w) * size_t(p.h) * 3);
    for (size_t i = 0; i < size_t(p.w) * size_t(p.h); ++i)
        for (int c = 0; c < 3; ++c) {
            float v = p.px[i * size_t(p.nc) + size_t(p.nc >= 3 ? c : 0)];
            out[i * 3 + size_t(c)] = std::clamp(std::round(255.0f * v), 0.0f, 255.0f);
        }
    return out;
}

std::vector<float> rgbFloat(const Picture& p) {
    std::vector<float> out(size_t(p.w) * size_t(p.h) * 3);
    for (size_t i = 0; i < size_t(p.w) * size_t(p.h); ++i)
        for (int c = 0; c < 3; ++c) out[i * 3 + size_t(c)] = p.px[i * size_t(p.nc) + size_t(p.nc >= 3 ? c : 0)];
    return out;
}

void silentTiffHandler(const char*, const char*, va_list) {}

bool readTiff(const char* path, Picture& p, std::string& error) {
    // Aqsis writes Photometric RGB with one sample for grey AOVs: libtiff warns; the data is fine.
    TIFFSetWarningHandler(silentTiffHandler);
    TIFF* tif = TIFFOpen(path, "r");
    if (!tif) {
        error = "cannot open as TIFF";
        return false;
    }
    uint32_t w = 0, h = 0;
    uint16_t spp = 1, bps = 8, format = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG;
    TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &w);
    TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &h);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
    TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &bps);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &format);
    TIFFGetFieldDefaulted(tif, TIFFTAG_PLANARCONFIG, &planar);
    const bool isFloat = format == SAMPLEFORMAT_IEEEFP && bps == 32;
    const bool isUint = format == SAMPLEFORMAT_UINT && (bps == 8 || bps == 16);
    if (w == 0 || h == 0 || spp < 1 || spp > 4 || !(isFloat || isUint)) {
        error = "unsupported TIFF (" + std::to_string(spp) + " samples of " + std::to_string(bps) +
                " bits, format " + std::to_string(format) + ")";
        TIFFClose(tif);
        return false;
    }
    p.w = int(w);
    p.h = int(h);
    p.nc = spp;
    p.integer = isUint;
    p.px.assign(size_t(w) * h * spp, 0.0f);
    const size_t bytes = bps / 8;
    auto sample = [&](const unsigned char* s) -> float {
        if (bps == 8) return float(*s) / 255.0f;
        if (bps == 16) {
            uint16_t v;
            std::memcpy(&v, s, 2);
            return float(v) / 65535.0f;
        }
        float v;
        std::memcpy(&v, s, 4);
        return v;
    };
    const bool separate = planar == PLANARCONFIG_SEPARATE && spp > 1;
    const int planes = separate ? spp : 1;    // one pass per plane when planar
    const size_t per = separate ? 1 : spp;    // samples a pixel in one buffer
    bool ok = true;
    if (TIFFIsTiled(tif)) {
        uint32_t tw = 0, th = 0;
        TIFFGetField(tif, TIFFTAG_TILEWIDTH, &tw);
        TIFFGetField(tif, TIFFTAG_TILELENGTH, &th);
        std::vector<unsigned char> buf(size_t(TIFFTileSize(tif)));
        for (int s = 0; s < planes && ok; ++s)
            for (uint32_t y0 = 0; y0 < h && ok; y0 += th)
                for (uint32_t x0 = 0; x0 < w && ok; x0 += tw) {
                    ok = TIFFReadTile(tif, buf.data(), x0, y0, 0, uint16_t(s)) >= 0;
                    for (uint32_t y = y0; ok && y < std::min(h, y0 + th); ++y)
                        for (uint32_t x = x0; x < std::min(w, x0 + tw); ++x)
                            for (size_t c = 0; c < per; ++c) {
                                const size_t src = ((size_t(y - y0) * tw + (x - x0)) * per + c) * bytes;
                                p.px[(size_t(y) * w + x) * spp + (separate ? size_t(s) : c)] =
                                    sample(&buf[src]);
                            }
                }
    } else {
        std::vector<unsigned char> buf(size_t(TIFFScanlineSize(tif)));
        for (int s = 0; s < planes && ok; ++s)
            for (uint32_t y = 0; y < h && ok; ++y) {
                ok = TIFFReadScanline(tif, buf.data(), y, uint16_t(s)) >= 0;
                for (uint32_t x = 0; ok && x < w; ++x)
                    for (size_t c = 0; c < per; ++c)
                        p.px[(size_t(y) * w + x) * spp + (separate ? size_t(s) : c)] =
                            sample(&buf[(size_t(x) * per + c) * bytes]);
            }
    }
    TIFFClose(tif);
    if (!ok) error = "TIFF read error";
    return ok;
}

bool readPng(const char* path, Picture& p, std::string& error) {
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&image, path)) {
        error = image.message;
        return false;
    }
    // As stored, 8 bits a sample (libpng's simplified reader converts 16-bit files to 8 bits).
    const bool alpha = image.format & PNG_FORMAT_FLAG_ALPHA;
    const bool colour = image.format & PNG_FORMAT_FLAG_COLOR;
    image.format = colour ? (alpha ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB) : (alpha ? PNG_FORMAT_GA : PNG_FORMAT_GRAY);
    p.w = int(image.width);
    p.h = int(image.height);
    p.nc = int(PNG_IMAGE_SAMPLE_CHANNELS(image.format));
    p.integer = true;
    std::vector<unsigned char> buf(PNG_IMAGE_SIZE(image));
    if (!png_image_finish_read(&image, nullptr, buf.data(), 0, nullptr)) {
        error = image.message;
        png_image_free(&image);
        return false;
    }
    p.px.resize(buf.size());
    for (size_t i = 0; i < buf.size(); ++i) p.px[i] = float(buf[i]) / 255.0f;
    return true;
}

bool readExr(const char* path, Picture& p, std::string& error) {
    try {
        Imf::RgbaInputFile in(path);
        const Imath::Box2i dw = in.dataWindow();
        p.w = dw.max.x - dw.min.x + 1;
        p.h = dw.max.y - dw.min.y + 1;
        p.nc = 4;
        p.integer = false;
        Imf::Array2D<Imf::Rgba> px(p.h, p.w);
        in.setFrameBuffer(&px[0][0] - dw.min.x - dw.min.y * p.w, 1, size_t(p.w));
        in.readPixels(dw.min.y, dw.max.y);
        p.px.resize(size_t(p.w) * size_t(p.h) * 4);
        for (int y = 0; y < p.h; ++y)
            for (int x = 0; x < p.w; ++x) {
                const Imf::Rgba& s = px[y][x];
                float* o = &p.px[(size_t(y) * size_t(p.w) + size_t(x)) * 4];
                o[0] = s.r;
                o[1] = s.g;
                o[2] = s.b;
                o[3] = s.a;
            }
        return true;
    } catch (const std::exception& e) {
        error = e.what();
        return false;
    }
}

bool readPicture(const char* path, Picture& p) {
    unsigned char magic[4] = {0, 0, 0, 0};
    FILE* f = std::fopen(path, "rb");
    if (!f) {
        std::fprintf(stderr, "imgcompare: cannot open %s: %s\n", path, std::strerror(errno));
        return false;
    }
    size_t n = std::fread(magic, 1, 4, f);
    std::fclose(f);
    std::string error;
    bool ok;
    if (n == 4 && magic[0] == 0x89 && magic[1] == 'P' && magic[2] == 'N' && magic[3] == 'G')
        ok = readPng(path, p, error);
    else if (n == 4 && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01)
        ok = readExr(path, p, error);
    else if (n == 4 && ((magic[0] == 'I' && magic[1] == 'I') || (magic[0] == 'M' && magic[1] == 'M')))
        ok = readTiff(path, p, error);
    else {
        ok = false;
        error = "not a TIFF, PNG or OpenEXR file";
    }
    if (!ok) std::fprintf(stderr, "imgcompare: %s: %s\n", path, error.c_str());
    return ok;
}

bool writeSideBySide(const char* path, int w, int h, const std::vector<float>& ours,
                     const std::vector<float>& ref) {
    const int W = 3 * w;
    std::vector<unsigned char> buf(size_t(W) * size_t(h) * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                const size_t i = (size_t(y) * size_t(w) + size_t(x)) * 3 + size_t(c);
                const size_t row = size_t(y) * size_t(W);
                const float a = ours[i], b = ref[i];
                buf[(row + size_t(x)) * 3 + size_t(c)] = (unsigned char)a;
                buf[(row + size_t(w + x)) * 3 + size_t(c)] = (unsigned char)b;
                buf[(row + size_t(2 * w + x)) * 3 + size_t(c)] =
                    (unsigned char)std::min(255.0f, 4.0f * std::fabs(a - b));
            }
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    image.width = png_uint_32(W);
    image.height = png_uint_32(h);
    image.format = PNG_FORMAT_RGB;
    if (!png_image_write_to_file(&image, path, 0, buf.data(), 0, nullptr)) {
        std::fprintf(stderr, "imgcompare: cannot write %s: %s\n", path, image.message);
        return false;
    }
    return true;
}

}  // namespace

// Every channel of an OpenEXR file as floats (exact for half and float), by name.
bool readExrChannels(const char* path, int& w, int& h,
                     std::vector<std::pair<std::string, std::vector<float>>>& channels) {
    try {
        Imf::InputFile in(path);
        const Imath::Box2i dw = in.header().dataWindow();
        w = dw.max.x - dw.min.x + 1;
        h = dw.max.y - dw.min.y + 1;
        Imf::FrameBuffer fb;
        for (auto it = in.header().channels().begin(); it != in.header().channels().end(); ++it)
            channels.push_back({it.name(), std::vector<float>(size_t(w) * size_t(h))});
        for (auto& [name, values] : channels)
            fb.insert(name,
                      Imf::Slice(Imf::FLOAT,
                                 reinterpret_cast<char*>(values.data() - dw.min.x - dw.min.y * w),
                                 sizeof(float), sizeof(float) * size_t(w)));
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);
        return true;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "imgcompare: %s: %s\n", path, e.what());
        return false;
    }
}

bool isExr(const char* path) {
    std::FILE* f = std::fopen(path, "rb");
    if (!f) return false;
    unsigned char magic[4] = {};
    const size_t n = std::fread(magic, 1, 4, f);
    std::fclose(f);
    return n == 4 && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01;
}

// --exact: 0 when the pixels are the same bits, 4 when not, 1 unreadable, 3 sizes differ.
int compareExact(const char* a, const char* b) {
    std::vector<std::pair<std::string, std::vector<float>>> ca, cb;
    int wa = 0, ha = 0, wb = 0, hb = 0;
    if (isExr(a) && isExr(b)) {
        if (!readExrChannels(a, wa, ha, ca) || !readExrChannels(b, wb, hb, cb)) return 1;
    } else {
        Picture pa, pb;
        if (!readPicture(a, pa) || !readPicture(b, pb)) return 1;
        wa = pa.w, ha = pa.h, wb = pb.w, hb = pb.h;
        ca.push_back({"samples", pa.px});
        cb.push_back({"samples", pb.px});
    }
    if (wa != wb || ha != hb) {
        std::printf("size differs: %dx%d vs %dx%d\n", wa, ha, wb, hb);
        return 3;
    }
    std::vector<std::string> names;
    size_t differing = 0;
    double largest = 0;
    for (const auto& [name, va] : ca) {
        const std::vector<float>* vb = nullptr;
        for (const auto& [nb, values] : cb)
            if (nb == name) vb = &values;
        if (!vb || vb->size() != va.size()) {
            names.push_back(name + " (missing)");
            ++differing;
            continue;
        }
        size_t here = 0;
        for (size_t i = 0; i < va.size(); ++i)
            if (std::memcmp(&va[i], &(*vb)[i], sizeof(float)) != 0) {
                ++here;
                if (std::isfinite(va[i]) && std::isfinite((*vb)[i]))
                    largest = std::max(largest, std::fabs(double(va[i]) - double((*vb)[i])));
            }
        if (here) names.push_back(name);
        differing += here;
    }
    if (ca.size() != cb.size()) names.push_back("channel count");
    if (names.empty()) {
        std::printf("identical\n");
        return 0;
    }
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ",") + n;
    std::printf("%zu values differ (largest %.3g) in %s\n", differing, largest, list.c_str());
    return 4;
}

int main(int argc, char** argv) {
    const char* sideBySide = nullptr;
    bool exact = false;
    std::vector<const char*> files;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--side-by-side") && i + 1 < argc) {
            sideBySide = argv[++i];
        } else if (!std::strcmp(argv[i], "--exact")) {
            exact = true;
        } else if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
            files.clear();
            break;
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            std::fprintf(stderr, "imgcompare: unknown option %s\n", argv[i]);
            return 2;
        } else {
            files.push_back(argv[i]);
        }
    }
    if (files.size() != 2) {
        std::fprintf(stderr,
                     "usage: imgcompare [--side-by-side OUT.png | --exact] OURS REFERENCE\n"
                     "  prints: rmse8 E  relrmse R  size WxH (exit 3 when the sizes differ)\n");
        return 2;
    }
    if (exact) return compareExact(files[0], files[1]);
    Picture ours, ref;
    if (!readPicture(files[0], ours) || !readPicture(files[1], ref)) return 1;
    if (ours.w != ref.w || ours.h != ref.h) {
        std::printf("size differs: %dx%d vs reference %dx%d\n", ours.w, ours.h, ref.w, ref.h);
        return 3;
    }
    const std::vector<float> a8 = rgb8(ours), b8 = rgb8(ref);
    double sum8 = 0;
    for (size_t i = 0; i < a8.size(); ++i) sum8 += double(a8[i] - b8[i]) * double(a8[i] - b8[i]);
    const double rmse8 = std::sqrt(sum8 / double(a8.size())) / 255.0;
    // Relative RMS: on 8-bit values unless both pictures are float.
    const bool floats = !ours.integer && !ref.integer;
    const std::vector<float> a = floats ? rgbFloat(ours) : a8, b = floats ? rgbFloat(ref) : b8;
    double sum = 0, mean = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        sum += double(a[i] - b[i]) * double(a[i] - b[i]);
        mean += double(b[i]);
    }
    const double rms = std::sqrt(sum / double(a.size()));
    mean /= double(b.size());
    const double rel = mean > 0 ? rms / mean : (rms > 0 ? INFINITY : 0.0);
    std::printf("rmse8 %.6f  relrmse %.6f  size %dx%d\n", rmse8, rel, ours.w, ours.h);
    if (sideBySide && !writeSideBySide(sideBySide, ours.w, ours.h, a8, b8)) return 1;
    return 0;
}
