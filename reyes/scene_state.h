// SceneBuilder's state (not an interface: scene.h is). Shared by the files that implement
// SceneBuilder: scene.cpp (structure, transformations, motion, objects, procedurals, textures)
// and scene_options.cpp (options and attributes).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "reyes/procedural.h"
#include "reyes/scene.h"

namespace reyes {

/// The first three numbers of a colour request (missing ones 0).
inline Vec3 vec3(const Floats& c) {
    Vec3 r(0.0f);
    for (size_t i = 0; i < 3 && i < c.size(); ++i) r[int(i)] = c[i];
    return r;
}

struct SceneBuilder::State {
    RenderOptions options;
    std::vector<RenderOptions> optionStack;
    std::vector<AttributesPtr> attrStack;
    MotionTransform ctm;
    std::vector<MotionTransform> ctmStack;
    bool inWorld = false;
    bool inFrame = false;
    MotionTransform worldToCamera;
    int frame = 0;
    std::unique_ptr<FrameScene> scene;
    std::vector<FrameLight> lights;
    std::map<std::string, int> lightHandles;
    std::vector<std::map<std::string, MotionTransform>> spaceStack{1};
    // Object definitions
    struct ObjectPrim {
        std::shared_ptr<const PrimitiveFactory> factory;
        AttributesPtr attrs;
        bool ownAttributes;
        MotionTransform localToObject;
        SourceLoc loc;
    };
    std::map<std::string, std::vector<ObjectPrim>> objects;
    // The objects at each open FrameBegin and WorldBegin: a definition lasts until the end of
    // the block it was made in (outside any frame: for the whole session).
    std::vector<std::map<std::string, std::vector<ObjectPrim>>> objectStack;
    std::vector<ObjectPrim>* defining = nullptr;
    std::string definingName;
    AttributesPtr attrsAtObjectBegin;
    MotionTransform ctmAtObjectBegin;
    // Motion blocks (the validator delivers them whole and consistent)
    bool inMotion = false;
    std::vector<float> motionTimes;
    std::vector<Request> motionRequests;
    uint32_t nextId = 0;
    // Procedural expansion: the world it continues (its objects), and the depth it makes
    const State* outer = nullptr;
    int proceduralDepth = 0;
    // Open SolidBegin blocks: the node each made, and the solid the attributes named before.
    struct OpenSolid {
        int node;
        int previousSolid;
    };
    std::vector<OpenSolid> solids;
};

}  // namespace reyes
