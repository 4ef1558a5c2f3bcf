#include "icache/record.h"

#include <algorithm>
#include <cmath>

namespace icache {

Record& Record::operator=(const Record& o) {
    P = o.P;
    N = o.N;
    E = o.E;
    for (int c = 0; c < 3; ++c) {
        rotationGradient[c] = o.rotationGradient[c];
        translationGradient[c] = o.translationGradient[c];
        dominant[c] = o.dominant[c];
    }
    R.store(o.R.load(std::memory_order_relaxed), std::memory_order_relaxed);
    Roriginal.store(o.Roriginal.load(std::memory_order_relaxed), std::memory_order_relaxed);
    Rmin = o.Rmin;
    Rmax = o.Rmax;
    Rmade = o.Rmade;
    time = o.time;
    owner = o.owner;
    tau = o.tau;
    temporalE = o.temporalE;
    for (int c = 0; c < 3; ++c) {
        temporalRotationGradient[c] = o.temporalRotationGradient[c];
        temporalTranslationGradient[c] = o.temporalTranslationGradient[c];
    }
    seed = o.seed;
    samples = o.samples;
    surface = o.surface;
    maxDistance = o.maxDistance;
    return *this;
}

}  // namespace icache
