// exrdiff: how far one image is from a reference, as the figures image tests and benchmarks
// quote: RMS of the RGB difference relative to the reference's mean, after averaging
// `--block` x `--block` pixel blocks (a converged reference's noise averages out first).
//   exrdiff [--block N] [--map OUT.pgm] IMAGE.exr REFERENCE.exr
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

}  // namespace

int main(int argc, char** argv) {
    int block = 1;
    const char* map = nullptr;
    std::vector<const char*> files;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--block") && i + 1 < argc) {
            block = std::atoi(argv[++i]);
        } else if (!std::strcmp(argv[i], "--map") && i + 1 < argc) {
            map = argv[++i];
        } else if (argv[i][0] == '-') {
            std::fprintf(stderr, "exrdiff: unknown option %s\n", argv[i]);
            return 2;
        } else {
            files.push_back(argv[i]);
        }
    }
    if (files.size() != 2 || block < 1) {
        std::fprintf(stderr, "usage: exrdiff [--block N] [--map OUT.pgm] IMAGE.exr REFERENCE.exr\n");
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
