#include <cfloat>
#include <cstdio>
#include <set>

#include "reyes/frame_renderer.h"
#include "util/parallel.h"

namespace reyes {

std::string substituteFrame(const std::string& name, int frame) {
    std::string out;
    for (size_t i = 0; i < name.size(); ++i) {
        if (name[i] != '#') {
            out += name[i];
            continue;
        }
        if (i + 1 < name.size() && name[i + 1] == '#') {
            out += '#';
            ++i;
            continue;
        }
        size_t j = i + 1;
        int width = 0;
        while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j])))
            width = width * 10 + (name[j++] - '0');
        if (j < name.size() && name[j] == 'f') {
            char buf[32];
            std::snprintf(buf, sizeof buf, "%0*d", std::min(width, 16), frame);
            out += buf;
            i = j;
        } else {
            out += '#';
        }
    }
    return out;
}

void FrameRenderer::planOutputs() {
    const RenderOptions& o = frame_.options;
    std::vector<std::string> names = {"R", "G", "B", "A", "Z"};
    auto standardSize = [](const std::string& n, ParamType& type) {
        static const std::set<std::string> vec = {"P", "N", "Ng", "dPdu", "dPdv", "I"};
        static const std::set<std::string> col = {"Cs", "Os", "Ci", "Oi"};
        static const std::set<std::string> flt = {"s", "t", "u", "v", "du", "dv"};
        if (vec.count(n))
            type = ParamType::Vector;
        else if (col.count(n))
            type = ParamType::Color;
        else if (flt.count(n))
            type = ParamType::Float;
        else
            return 0;
        return type == ParamType::Float ? 1 : 3;
    };
    for (DisplaySpec d : o.displays) {
        d.name = substituteFrame(d.name, frame_.frameNumber);
        if (isScreenDisplay(d.type)) {
            warnOnce("Display: \"" + d.type + "\" is a screen display, not supported by this " +
                         "renderer; skipped (-o FILE writes the image)",
                     d.loc);
            continue;
        }
        if (d.type == "null") continue;
        OutputPlan plan;
        plan.display = d;
        const std::string& m = d.mode;
        auto add = [&](int src, const std::string& name, bool color) {
            plan.source.push_back(src);
            plan.names.push_back(name);
            plan.isColor.push_back(color);
        };
        static const std::set<std::string> standardModes = {"rgb", "rgba", "rgbz", "rgbaz",
                                                            "a",   "z",    "az",   "rgbai"};
        if (standardModes.count(m)) {
            if (m.find("rgb") != std::string::npos) {
                add(0, "R", true);
                add(1, "G", true);
                add(2, "B", true);
            }
            if (m.find('a') != std::string::npos) add(3, "A", false);
            if (m.find('z') != std::string::npos) add(4, "Z", false);
        } else {
            // An AOV: "color diffuse", a DisplayChannel name, or a standard variable.
            std::string name, why;
            TypeDecl decl;
            bool typed = false;
            if (isInlineDeclaration(m)) {
                auto dd = parseTypeDecl(m, &name, &why);
                if (dd) {
                    decl = *dd;
                    typed = true;
                }
            } else {
                name = m;
                for (const ChannelSpec& c : o.channels)
                    if (c.name == name) {
                        decl = c.decl;
                        typed = true;
                    }
            }
            if (name.empty()) {
                warnOnce("Display \"" + d.name + "\": bad mode \"" + m + "\"; skipped", d.loc);
                continue;
            }
            ParamType type = ParamType::Float;
            int size;
            if (typed) {
                type = decl.type;
                size = decl.elementSize(3);
            } else {
                size = standardSize(name, type);
                if (size == 0) {
                    warnOnce("Display \"" + d.name + "\": AOV \"" + name +
                                 "\" is not declared (use DisplayChannel); taken as a float",
                             d.loc);
                    size = 1;
                }
            }
            if (name == "Ci" || name == "rgb") {
                add(0, "R", true);
                add(1, "G", true);
                add(2, "B", true);
            } else {
                int offset = -1;
                for (const AovSpec& a : aovs_)
                    if (a.name == name) offset = a.offset;
                // Channel c of the AOV: name.R/G/B for colours, .X/Y/Z for triples, .0.. else.
                auto channel = [&](int c) {
                    if (size == 3)
                        return name + (type == ParamType::Color ? std::string(".") + "RGB"[c]
                                                                : std::string(".") + "XYZ"[c]);
                    return size > 1 ? name + "." + std::to_string(c) : name;
                };
                if (offset < 0) {
                    offset = aovSize_;
                    aovs_.push_back({name, size, type, aovSize_});
                    aovSize_ += size;
                    for (int c = 0; c < size; ++c) names.push_back(channel(c));
                }
                for (int c = 0; c < size; ++c)
                    add(5 + offset + c, channel(c), type == ParamType::Color);
            }
        }
        outputs_.push_back(std::move(plan));
    }
    channelNames_ = std::move(names);
}

ImageMetadata FrameRenderer::imageMetadata(double renderSeconds) const {
    ImageMetadata meta;
    meta.frame = frame_.frameNumber;
    meta.worldToCamera = frame_.worldToCamera.at(camera_.shutterOpen());
    Mat4 ndc(1.0f);
    ndc[0][0] = 1.0f / float(camera_.xres());
    ndc[1][1] = 1.0f / float(camera_.yres());
    meta.worldToNDC =
        ndc * camera_.screenToRaster() * camera_.cameraToScreen() * meta.worldToCamera;
    meta.renderSeconds = renderSeconds;
    meta.cropX0 = camera_.cropX0;
    meta.cropX1 = camera_.cropX1;
    meta.cropY0 = camera_.cropY0;
    meta.cropY1 = camera_.cropY1;
    meta.threads = settings_.threads;
    return meta;
}

void FrameRenderer::beginImage() {
    const int w = camera_.xres(), h = camera_.yres();
    // Empty pixels have infinite depth.
    std::vector<float> empty(channelNames_.size(), 0.0f);
    empty[4] = FLT_MAX;
    if (settings_.onImage) {
        fb_ = FrameBuffer(w, h, channelNames_);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) std::copy(empty.begin(), empty.end(), fb_.pixel(x, y));
    }
    writers_.clear();
    writers_.resize(outputs_.size());
    writerErrors_.assign(outputs_.size(), std::string());
    if (settings_.writeDisplays) {
        const ImageMetadata meta = imageMetadata(0);
        parallel::forEach(0, outputs_.size(), [&](size_t k) {
            writers_[k] =
                openImageWriter(outputs_[k], w, h, frame_.options, meta, writerErrors_[k]);
        });
    }
    // Bands: the bucket rows, and 16-row bands above and below the crop window.
    std::vector<int> rows, blocks;
    auto uncovered = [&](int from, int to) {
        for (int y = from; y < to; y += 16) {
            rows.push_back(y);
            blocks.push_back(0);
        }
    };
    uncovered(0, std::min(h, camera_.cropY0));
    for (int j = 0; j < nby_; ++j) {
        rows.push_back(buckets_[size_t(j) * size_t(nbx_)]->y0);
        blocks.push_back(nbx_);
    }
    uncovered(std::max(0, camera_.cropY1), h);
    bands_ = std::make_unique<ImageBands>(
        w, h, channelNames_, empty, rows, blocks, [this](const FrameBuffer& band) {
            if (settings_.onImage)
                for (int y = band.y0(); y < band.y0() + band.height(); ++y)
                    std::copy(band.pixel(0, y),
                              band.pixel(0, y) + size_t(band.width()) * channelNames_.size(),
                              fb_.pixel(0, y));
            // The displays at once (each file its own).
            parallel::forEach(0, writers_.size(), [&](size_t k) {
                if (writers_[k] && !writers_[k]->write(band, writerErrors_[k])) writers_[k].reset();
            });
        });
}

void FrameRenderer::writeBucket(const Bucket& b, const std::vector<float>& pixels) {
    const int stride = 5 + aovSize_;
    if (imager_ && b.x1 > b.x0 && b.y1 > b.y0) {
        // The imager sees the bucket's filtered pixels as a grid: P the pixel's raster
        // centre, Ci its (premultiplied) colour, Oi and alpha its coverage.
        ShadingGrid g;
        g.nu = b.x1 - b.x0 - 1;
        g.nv = b.y1 - b.y0 - 1;
        const size_t n = g.count();
        g.P.resize(n);
        g.Ci.resize(n);
        g.Oi.resize(n);
        g.alpha.resize(n);
        g.s.resize(n);
        g.t.resize(n);
        const float xres = float(std::max(1, frame_.options.xres));
        const float yres = float(std::max(1, frame_.options.yres));
        for (size_t i = 0; i < n; ++i) {
            const float* src = &pixels[i * size_t(stride)];
            int x = b.x0 + int(i % size_t(g.nu + 1)), y = b.y0 + int(i / size_t(g.nu + 1));
            g.P[i] = Vec3(float(x) + 0.5f, float(y) + 0.5f, 0.0f);
            g.s[i] = (float(x) + 0.5f) / xres;  // Aqsis gives imagers s and t across the image
            g.t[i] = (float(y) + 0.5f) / yres;
            g.Ci[i] = Vec3(src[0], src[1], src[2]);
            g.Oi[i] = Vec3(src[3]);
            g.alpha[i] = src[3];
        }
        GridServices services(lights_none_, frame_, Mat4(1.0f), camera_.shutterOpen(),
                              imagerAttributes_, textures_.get(), camera_);
        imager_->run(g, services);
        std::vector<float> out = pixels;
        for (size_t i = 0; i < n; ++i) {
            float* dst = &out[i * size_t(stride)];
            dst[0] = g.Ci[i].x;
            dst[1] = g.Ci[i].y;
            dst[2] = g.Ci[i].z;
            dst[3] = g.alpha[i];
        }
        copyBucket(b, out);
        return;
    }
    copyBucket(b, pixels);
}

void FrameRenderer::copyBucket(const Bucket& b, const std::vector<float>& pixels) {
    if (bands_) bands_->put(b.x0, b.y0, b.x1, b.y1, pixels.data());
}

void FrameRenderer::finishImage(double renderSeconds) {
    if (!bands_) return;
    bands_->finish();
    imageRowsHeld_ = bands_->peakRows();
    bands_.reset();
    if (settings_.onImage) settings_.onImage(fb_, frame_);
    const ImageMetadata meta = imageMetadata(renderSeconds);
    parallel::forEach(0, writers_.size(), [&](size_t k) {
        if (writers_[k] && !writers_[k]->finish(meta, writerErrors_[k])) writers_[k].reset();
    });
    // Their errors said in their order.
    for (size_t k = 0; k < outputs_.size(); ++k)
        if (!writerErrors_[k].empty())
            diag_.report(ErrorCode::System, Severity::Error, outputs_[k].display.loc,
                         "Display \"" + outputs_[k].display.name + "\": " + writerErrors_[k]);
    writers_.clear();
    fb_ = FrameBuffer();
}

}  // namespace reyes
