/* A DynamicLoad plug-in for the tests: what it makes through the C binding must render exactly
 * as the same requests written in RIB (tests/procedural_test.cpp holds that RIB).
 * Parameter string "scene": the geometry; "errors": calls the tests expect reported. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ri.h"

static int frees = 0;

RtPointer ConvertParameters(RtString paramstr) {
    char* copy = (char*)malloc(strlen(paramstr) + 1);
    strcpy(copy, paramstr);
    return copy;
}

static RtVoid nestedDisk(RtPointer data, RtFloat detail) {
    (void)detail;
    RiTranslate(*(float*)data, 0, 0);
    RiDisk(0, 0.2f, 360, RI_NULL);
}

static RtVoid freeNested(RtPointer data) {
    ++frees;
    free(data);
}

static void scene(void) {
    RtColor red = {1, 0.2f, 0.1f};
    RtPoint quad[4] = {{-0.9f, -0.9f, 0}, {-0.3f, -0.9f, 0}, {-0.3f, -0.3f, 0}, {-0.9f, -0.3f, 0}};
    RtColor quadCs[4] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
    RtInt nverts[2] = {3, 3}, verts[6] = {0, 1, 2, 0, 2, 3};
    RtPoint tri[4] = {{0.3f, -0.9f, 0}, {0.9f, -0.9f, 0}, {0.9f, -0.3f, 0}, {0.3f, -0.3f, 0}};
    RtColor triCs[2] = {{0.2f, 0.4f, 0.6f}, {0.8f, 0.6f, 0.1f}};
    RtPoint patch[16];
    const RtFloat grid[4] = {0.3f, 0.5f, 0.7f, 0.9f};
    RtFloat kd = 0.7f, width = 0.05f;
    RtPoint curve[4] = {{-0.9f, 0.9f, 0}, {-0.5f, 0.5f, 0}, {-0.1f, 0.9f, 0}, {0.3f, 0.5f, 0}};
    RtInt curveVerts[1] = {4};
    RtBound bound = {-0.2f, 0.2f, -0.2f, 0.2f, -0.1f, 0.1f};
    float* shift;
    int i, j;
    for (j = 0; j < 4; ++j)
        for (i = 0; i < 4; ++i) {
            patch[j * 4 + i][0] = grid[i]; /* the RIB's numbers exactly */
            patch[j * 4 + i][1] = grid[j];
            patch[j * 4 + i][2] = (i == 1 || i == 2) && (j == 1 || j == 2) ? -0.3f : 0.0f;
        }
    RiDeclare("mykd", "uniform float");
    RiAttributeBegin();
    RiColor(red);
    RiTranslate(-0.5f, 0.4f, 0);
    RiSphere(0.3f, -0.3f, 0.3f, 360, RI_NULL);
    RiAttributeEnd();
    RiAttributeBegin();
    RiSurface("matte", "mykd", &kd, RI_NULL);
    RiPolygon(4, RI_P, (RtPointer)quad, RI_CS, (RtPointer)quadCs, RI_NULL);
    RiAttributeEnd();
    RiPointsPolygons(2, nverts, verts, RI_P, (RtPointer)tri, "uniform color Cs", (RtPointer)triCs,
                     RI_NULL);
    RiPatchMesh(RI_BICUBIC, 4, RI_NONPERIODIC, 4, RI_NONPERIODIC, RI_P, (RtPointer)patch, RI_NULL);
    RiBasis(RiBezierBasis, RI_BEZIERSTEP, RiBezierBasis, RI_BEZIERSTEP);
    RiCurves(RI_CUBIC, 1, curveVerts, RI_NONPERIODIC, RI_P, (RtPointer)curve, "constantwidth",
             (RtPointer)&width, RI_NULL);
    shift = (float*)malloc(sizeof(float));
    *shift = 0.5f;
    RiAttributeBegin();
    RiTranslate(0, 0.1f, 0);
    RiProcedural(shift, bound, nestedDisk, freeNested);
    RiAttributeEnd();
}

static void errors(void) {
    RtPoint quad[4] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    RtFloat value = 1;
    RiSphere(0.5f, -0.5f, 0.5f, 360, "bogus", (RtPointer)&value, RI_NULL);   /* undeclared */
    RiPolygon(4, RI_P, (RtPointer)quad, "varying float[0] bad", (RtPointer)&value, RI_NULL);
    RiAttributeEnd();                                                        /* unbalanced */
    RiFormat(10, 10, 1);                                                     /* not in world */
}

RtVoid Subdivide(RtPointer data, RtFloat detail) {
    (void)detail;
    if (strcmp((const char*)data, "scene") == 0) scene();
    if (strcmp((const char*)data, "errors") == 0) errors();
}

/* How many nested procedurals have been freed (the test looks it up with dlsym). */
int TestPluginFrees(void) { return frees; }

RtVoid Free(RtPointer data) { free(data); }
