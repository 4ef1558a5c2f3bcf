// exrdiff: how far one image is from a reference, as the figures image tests and benchmarks
// quote: RMS of the RGB difference relative to the reference's mean, after averaging
// `--block` x `--block` pixel blocks (a converged reference's noise averages out first).
//   exrdiff [--block N] [--map OUT.pgm] IMAGE.exr REFERENCE.exr
//   exrdiff --flicker [--block N] I_1.exr .. I_n.exr -- R_1.exr .. R_n.exr
//   exrdiff --outliers IMAGE.exr  pixels brighter than 1.3x the mean of their 5x5 neighbours
//                                 (isolated bright dots: a cache's speckle)
//   exrdiff --exact A.exr B.exr   exit 0 iff every pixel's R, G, B and A are the same bits
//                                 (the files' headers, e.g. their render times, may differ)
// --flicker measures the temporal noise of a sequence against a reference sequence (the
// temporal caching issue's metric): F = the mean over frames t = 2..n and N x N blocks (8 by
// default) of |(I_t - I_t-1) - (R_t - R_t-1)|, of the blocks' mean of R, G and B, divided by
// the reference's mean. A steady error does not count; a change the reference has does not.
// --map writes where they differ: grey 128 where they agree, brighter where IMAGE is brighter,
// darker where it is darker, full scale at 50% of the reference's mean. A reference rendered
// with a CropWindow is compared with the part of IMAGE its data window covers.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <ImfArray.h>
#include <ImfRgbaFile.h>

namespace {

bool readRgb(const char* path, int& w, int& h, std::vector<double>& rgb, Imath::Box2i& window) {
    try {
        Imf::RgbaInputFile in(path);
        const Imath::Box2i dw = in.dataWindow();
        window = dw;
        w = dw.max.x - dw.min.x + 1;
        h = dw.max.y - dw.min.y + 1;
        Imf::Array2D<Imf::Rgba> px(h, w);
        in.setFrameBuffer(&px[0][0] - dw.min.x - dw.min.y * w, 1, size_t(w));
        in.readPixels(dw.min.y, dw.max.y);
        rgb.resize(size_t(w) * size_t(h) * 3);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const Imf::Rgba& p = px[y][x];
                double* o = &rgb[(size_t(y) * size_t(w) + size_t(x)) * 3];
                o[0] = p.r;
                o[1] = p.g;
                o[2] = p.b;
            }
        return true;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "exrdiff: %s: %s\n", path, e.what());
        return false;
    }
}

// The mean of R, G and B over each block x block block of an image, row by row.
std::vector<double> blockMeans(const std::vector<double>& rgb, int w, int h, int block) {
    std::vector<double> out;
    for (int by = 0; by + block <= h; by += block)
        for (int bx = 0; bx + block <= w; bx += block) {
            double sum = 0;
            for (int y = by; y < by + block; ++y)
                for (int x = bx; x < bx + block; ++x)
                    for (int c = 0; c < 3; ++c)
                        sum += rgb[(size_t(y) * size_t(w) + size_t(x)) * 3 + size_t(c)];
            out.push_back(sum / (3.0 * block * block));
        }
    return out;
}

int flicker(const std::vector<const char*>& images, const std::vector<const char*>& references,
            int block) {
    if (images.size() != references.size() || images.size() < 2) {
        std::fprintf(stderr,
                     "exrdiff: --flicker wants as many images as references, at least 2 "
                     "of each, the references after --\n");
        return 2;
    }
    std::vector<std::vector<double>> I, R;
    int w0 = -1, h0 = -1;
    for (size_t k = 0; k < images.size(); ++k)
        for (const char* path : {images[k], references[k]}) {
            int w, h;
            std::vector<double> rgb;
            Imath::Box2i window;
            if (!readRgb(path, w, h, rgb, window)) return 1;
            if (w0 < 0) {
                w0 = w;
                h0 = h;
            } else if (w != w0 || h != h0) {
                std::fprintf(stderr, "exrdiff: %s is %dx%d, the first image %dx%d\n", path, w, h,
                             w0, h0);
                return 1;
            }
            (path == images[k] ? I : R).push_back(blockMeans(rgb, w, h, block));
        }
    double level = 0, sum = 0;
    size_t count = 0;
    for (const auto& r : R)
        for (double v : r) level += v;
    level /= double(R.size() * R[0].size());
    if (R[0].empty() || !(level > 0)) {
        std::fprintf(stderr, "exrdiff: the references are black (or smaller than a block)\n");
        return 1;
    }
    // How much each sequence changes by itself: the reference's change is its true change
    // plus its own noise, a floor under F that no image sequence can go below.
    double imageChange = 0, referenceChange = 0;
    for (size_t t = 1; t < I.size(); ++t)
        for (size_t b = 0; b < I[t].size(); ++b) {
            sum += std::fabs((I[t][b] - I[t - 1][b]) - (R[t][b] - R[t - 1][b]));
            imageChange += std::fabs(I[t][b] - I[t - 1][b]);
            referenceChange += std::fabs(R[t][b] - R[t - 1][b]);
            ++count;
        }
    const double F = sum / double(count) / level;
    std::printf(
        "flicker F %.5f over %zu frame pairs and %zu blocks of %dx%d; reference mean %.5f; "
        "change alone: images %.5f, references %.5f\n",
        F, I.size() - 1, I[0].size(), block, block, level, imageChange / double(count) / level,
        referenceChange / double(count) / level);
    return 0;
}

}  // namespace

// --exact: the pixels (RGBA, as stored) bit for bit.
int exact(const char* a, const char* b) {
    try {
        Imf::RgbaInputFile fa(a), fb(b);
        const Imath::Box2i wa = fa.dataWindow(), wb = fb.dataWindow();
        if (wa != wb) {
            std::printf("exrdiff: %s and %s have different data windows\n", a, b);
            return 1;
        }
        const int w = wa.max.x - wa.min.x + 1, h = wa.max.y - wa.min.y + 1;
        Imf::Array2D<Imf::Rgba> pa(h, w), pb(h, w);
        fa.setFrameBuffer(&pa[0][0] - wa.min.x - wa.min.y * w, 1, size_t(w));
        fa.readPixels(wa.min.y, wa.max.y);
        fb.setFrameBuffer(&pb[0][0] - wb.min.x - wb.min.y * w, 1, size_t(w));
        fb.readPixels(wb.min.y, wb.max.y);
        size_t differ = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const Imf::Rgba &p = pa[y][x], &q = pb[y][x];
                differ += p.r.bits() != q.r.bits() || p.g.bits() != q.g.bits() ||
                          p.b.bits() != q.b.bits() || p.a.bits() != q.a.bits();
            }
        if (differ == 0) {
            std::printf("identical pixels (%dx%d)\n", w, h);
            return 0;
        }
        std::printf("%zu of %d pixels differ\n", differ, w * h);
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "exrdiff: %s\n", e.what());
        return 2;
    }
}

// --outliers: the count of pixels whose R+G+B exceeds 1.3 times the mean of the other 24 of
// their 5x5 neighbourhood (borders left out).
int outliers(const char* path) {
    int w = 0, h = 0;
    std::vector<double> rgb;
    Imath::Box2i window;
    if (!readRgb(path, w, h, rgb, window)) return 1;
    auto lum = [&](int x, int y) {
        const double* p = &rgb[(size_t(y) * size_t(w) + size_t(x)) * 3];
        return p[0] + p[1] + p[2];
    };
    size_t count = 0, pixels = 0;
    for (int y = 2; y + 2 < h; ++y)
        for (int x = 2; x + 2 < w; ++x) {
            double around = 0;
            for (int dy = -2; dy <= 2; ++dy)
                for (int dx = -2; dx <= 2; ++dx)
                    if (dx || dy) around += lum(x + dx, y + dy);
            count += lum(x, y) > 1.3 * around / 24.0;
            ++pixels;
        }
    std::printf("%zu of %zu pixels brighter than 1.3x their 5x5 neighbourhood\n", count, pixels);
    return 0;
}

int main(int argc, char** argv) {
    if (argc == 4 && !std::strcmp(argv[1], "--exact")) return exact(argv[2], argv[3]);
    if (argc == 3 && !std::strcmp(argv[1], "--outliers")) return outliers(argv[2]);
    int block = 1;
    bool blockGiven = false, flickerMode = false;
    const char* map = nullptr;
    std::vector<const char*> files, references;
    bool afterSeparator = false;
    for (int i = 1; i < argc; ++i) {
        if (afterSeparator) {
            references.push_back(argv[i]);
        } else if (!std::strcmp(argv[i], "--")) {
            afterSeparator = true;
        } else if (!std::strcmp(argv[i], "--flicker")) {
            flickerMode = true;
        } else if (!std::strcmp(argv[i], "--block") && i + 1 < argc) {
            block = std::atoi(argv[++i]);
            blockGiven = true;
        } else if (!std::strcmp(argv[i], "--map") && i + 1 < argc) {
            map = argv[++i];
        } else if (argv[i][0] == '-') {
            std::fprintf(stderr, "exrdiff: unknown option %s\n", argv[i]);
            return 2;
        } else {
            files.push_back(argv[i]);
        }
    }
    if (flickerMode) {
        if (block < 1) return 2;
        return flicker(files, references, blockGiven ? block : 8);
    }
    if (files.size() != 2 || block < 1 || afterSeparator) {
        std::fprintf(
            stderr,
            "usage: exrdiff [--block N] [--map OUT.pgm] IMAGE.exr REFERENCE.exr\n"
            "       exrdiff --flicker [--block N] I_1.exr .. I_n.exr -- R_1.exr .. R_n.exr\n"
            "       exrdiff --exact A.exr B.exr\n"
            "       exrdiff --outliers IMAGE.exr\n");
        return 2;
    }
    int w, h, rw, rh;
    std::vector<double> a, r;
    Imath::Box2i aw, rwin;
    if (!readRgb(files[0], w, h, a, aw) || !readRgb(files[1], rw, rh, r, rwin)) return 1;
    if (w != rw || h != rh) {
        // A cropped reference: the image's pixels over the reference's window.
        const bool inside = rwin.min.x >= aw.min.x && rwin.min.y >= aw.min.y && rwin.max.x <= aw.max.x &&
                            rwin.max.y <= aw.max.y;
        if (!inside) {
            std::fprintf(stderr, "exrdiff: %s is %dx%d, %s is %dx%d and not a window of it\n", files[0], w, h,
                         files[1], rw, rh);
            return 1;
        }
        std::vector<double> cut(size_t(rw) * size_t(rh) * 3);
        for (int y = 0; y < rh; ++y)
            for (int x = 0; x < rw; ++x)
                for (int c = 0; c < 3; ++c)
                    cut[(size_t(y) * size_t(rw) + size_t(x)) * 3 + size_t(c)] =
                        a[(size_t(y + rwin.min.y - aw.min.y) * size_t(w) + size_t(x + rwin.min.x - aw.min.x)) * 3 +
                          size_t(c)];
        a.swap(cut);
        w = rw;
        h = rh;
    }
    double sum2 = 0, level = 0, mine = 0;
    size_t n = 0;
    for (int by = 0; by + block <= h; by += block)
        for (int bx = 0; bx + block <= w; bx += block)
            for (int c = 0; c < 3; ++c) {
                double sa = 0, sr = 0;
                for (int y = by; y < by + block; ++y)
                    for (int x = bx; x < bx + block; ++x) {
                        const size_t i = (size_t(y) * size_t(w) + size_t(x)) * 3 + size_t(c);
                        sa += a[i];
                        sr += r[i];
                    }
                sa /= block * block;
                sr /= block * block;
                sum2 += (sa - sr) * (sa - sr);
                level += sr;
                mine += sa;
                ++n;
            }
    if (n == 0 || !(level > 0)) {
        std::fprintf(stderr, "exrdiff: the reference is black\n");
        return 1;
    }
    if (map) {
        const double scale = 127.0 / (0.5 * level / double(n));
        FILE* f = std::fopen(map, "wb");
        if (!f) {
            std::fprintf(stderr, "exrdiff: cannot write %s\n", map);
            return 1;
        }
        std::fprintf(f, "P5\n%d %d\n255\n", w, h);
        for (size_t i = 0; i < size_t(w) * size_t(h); ++i) {
            const double d = (a[3 * i] + a[3 * i + 1] + a[3 * i + 2] - r[3 * i] - r[3 * i + 1] - r[3 * i + 2]) / 3;
            std::fputc(int(std::lround(std::fmin(255.0, std::fmax(0.0, 128.0 + d * scale)))), f);
        }
        std::fclose(f);
    }
    std::printf("relative RMSE %.4f (%.2f%%) over %zu blocks of %dx%d; mean %.5f, reference %.5f\n",
                std::sqrt(sum2 / double(n)) / (level / double(n)),
                100 * std::sqrt(sum2 / double(n)) / (level / double(n)), n / 3, block, block,
                mine / double(n), level / double(n));
    return 0;
}
