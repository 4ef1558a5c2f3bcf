// Checks requests against RISpec's block structure and argument rules before the target sees
// them, so that targets receive balanced blocks, consistent motion blocks and primitives whose
// primitive variables have exactly the sizes their storage classes require. Private to
// ribparse.
#pragma once

#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "request.h"
#include "util/diagnostics.h"

namespace reyes {

class Validator {
public:
    using Emit = std::function<void(Request&)>;

    Validator(Diagnostics& diag, Emit emit);

    /// Checks `r` and passes it on (with any End requests needed to close blocks it closes).
    void submit(Request& r);
    /// End of input: reports and closes blocks that are still open.
    void finish(const SourceLoc& end);
    /// Starts inside a world block (archives read for procedurals hold world requests only).
    void startInWorld();
    /// Knows the object and light handles `other` knows (a procedural sees its world's).
    void knowHandlesOf(const Validator& other) {
        objects_.insert(other.objects_.begin(), other.objects_.end());
        lights_.insert(other.lights_.begin(), other.lights_.end());
    }
    /// Components of a colour, as ColorSamples set them.
    int colorSamples() const { return nColor_.back(); }
    /// The current Basis steps (patch meshes count their patches with them).
    int ustep() const { return steps_.back().ustep; }
    int vstep() const { return steps_.back().vstep; }
    bool inMotion() const { return motion_ != nullptr; }

private:
    enum class Block : uint8_t { Frame, World, Attribute, Transform, Solid, Object, Resource };
    struct Open {
        Block kind;
        SourceLoc loc;
        std::string solidOp;
    };
    struct Steps {
        int ustep = 3;
        int vstep = 3;
    };
    struct Motion {
        Request begin;
        std::vector<Request> samples;
        bool broken = false;
    };

    bool checkContext(const Request& r);
    bool checkArguments(Request& r);
    bool checkPrimitive(Request& r);
    bool checkParams(Request& r);
    void handleEnd(Request& r, Block kind);
    void handleInMotion(Request& r);
    void finishMotion(Request& end);
    void push(Block kind, const Request& r);
    void pop();
    void closeBlock(const Open& open, const SourceLoc& loc);
    void track(const Request& r);
    bool inWorld() const { return worldDepth_ > 0; }
    bool inObject() const { return objectDepth_ > 0; }
    bool error(ErrorCode code, const Request& r, const char* fmt, ...)
        __attribute__((format(printf, 4, 5)));
    void warning(ErrorCode code, const Request& r, const char* fmt, ...)
        __attribute__((format(printf, 4, 5)));

    Diagnostics& diag_;
    Emit emit_;
    std::vector<Open> blocks_;
    size_t baseDepth_ = 0;
    int worldDepth_ = 0;
    int objectDepth_ = 0;
    std::vector<Steps> steps_{Steps{}};
    std::vector<int> nColor_{3};
    std::unique_ptr<Motion> motion_;
    std::set<std::string> lights_;
    std::set<std::string> objects_;
    std::string objectBeingDefined_;
};

}  // namespace reyes
