// Benchmark scenes, written as RIB: a film-style field of bicubic patch meshes and
// subdivision surfaces (the 1920x1080 frame), and stand-ins for the three kinds of
// production file Aqsis 1.8.4 is timed on (a bike of bicubic patches, a deformation-blurred
// primitive zoo, a shot with depth of field and motion blur at 6x6 samples).
#pragma once

#include <string>

namespace reyes::bench {

struct FieldScene {
    int objects =
        3000;  ///< half patch meshes (120 bicubic patches), half subdivision meshes (96 faces)
    double movingFraction = 0.5;
    int xres = 1920, yres = 1080;
    int pixelSamples = 4;
    float shadingRate = 1;
};

/// The frame: objects on a ground plane seen in perspective, some moving.
std::string fieldScene(const FieldScene& s);
/// ~10K bicubic patches: tubes, wheels and panels of a bike-like assembly.
std::string bikeScene();
/// Every primitive, deformation-blurred (MotionBegin around the geometry).
std::string zooScene();
/// Depth of field and motion blur at 6x6 samples over a cluttered set.
std::string shotScene();

}  // namespace reyes::bench
