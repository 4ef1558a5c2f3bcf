/* Sphereflake: a DynamicLoad procedural plug-in (RISpec 3.2 §5.7) shipped with reyes.
 *
 *     Procedural "DynamicLoad" ["sphereflake" "LEVELS"] [-2 2 -2 2 -2 2]
 *
 * A unit sphere with nine spheres of a third its size around it, each again a flake, LEVELS
 * deep. Every child is its own procedural (RiProcedural with this plug-in's subdivide
 * function), so only the parts that reach the screen are made, and a child whose bound covers
 * less than a few pixels ends the recursion with a plain sphere: that is what the detail
 * argument is for. */
#include <math.h>
#include <stdlib.h>

#include "ri.h"

typedef struct {
    int levels;
    int depth;
} Flake;

static Flake* newFlake(int levels, int depth) {
    Flake* f = (Flake*)malloc(sizeof(Flake));
    if (f) {
        f->levels = levels;
        f->depth = depth;
    }
    return f;
}

RtPointer ConvertParameters(RtString paramstr) {
    int levels = paramstr ? atoi(paramstr) : 3;
    if (levels < 0) levels = 0;
    if (levels > 12) levels = 12;
    return newFlake(levels, 0);
}

static RtVoid subdivideFlake(RtPointer data, RtFloat detail) {
    const Flake* f = (const Flake*)data;
    if (!f) return;
    RtColor c = {0.9f - 0.15f * (f->depth % 5), 0.5f + 0.1f * (f->depth % 4),
                 0.3f + 0.15f * (f->depth % 3)};
    RiColor(c);
    RiSphere(1, -1, 1, 360, RI_NULL);
    /* Children whose bound is a few pixels wide would be smaller than a micropolygon. */
    if (f->levels == 0 || detail < 16) return;
    /* Six around the equator, three above, each sitting on the parent's surface. */
    for (int k = 0; k < 9; ++k) {
        float azimuth = k < 6 ? 60.0f * (float)k : 120.0f * (float)(k - 6) + 30.0f;
        float elevation = k < 6 ? 0.0f : 50.0f;
        Flake* child = newFlake(f->levels - 1, f->depth + 1);
        if (!child) return;
        RtBound bound = {-2, 2, -2, 2, -2, 2};
        RiAttributeBegin();
        RiRotate(azimuth, 0, 0, 1);
        RiRotate(-elevation, 0, 1, 0);
        RiTranslate(1.0f + 1.0f / 3.0f, 0, 0);
        RiScale(1.0f / 3.0f, 1.0f / 3.0f, 1.0f / 3.0f);
        RiProcedural(child, bound, subdivideFlake, free);
        RiAttributeEnd();
    }
}

RtVoid Subdivide(RtPointer data, RtFloat detail) { subdivideFlake(data, detail); }

RtVoid Free(RtPointer data) { free(data); }
