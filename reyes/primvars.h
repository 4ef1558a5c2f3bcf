// Primitive variables of a primitive (everything in its parameter list but the positions), and
// their interpolation onto grids through per-vertex stencils the primitive computes.
#pragma once

#include <string>
#include <vector>

#include "reyes/surface.h"
#include "ribparse/params.h"

namespace reyes {

/// How one grid vertex reads each storage class: indices and weights into the primitive's
/// arrays. Varying and facevarying use up to 4 (bilinear), vertex up to 20 (bicubic, Gregory).
struct Stencil {
    int uniform = 0;
    int nVarying = 0;
    int varying[4] = {};
    float varyingW[4] = {};
    int nFaceVarying = 0;
    int faceVarying[4] = {};
    float faceVaryingW[4] = {};
    int nVertex = 0;
    int vertex[20] = {};  // Gregory patches have 20 control points
    float vertexW[20] = {};
};

class Primvars {
public:
    Primvars() = default;
    /// Takes the parameters of a (validated) primitive, leaving out positions (P, Pw, Pz).
    /// Colours become RGB (ColorSamples other than 3 are not supported: their first three
    /// components are used).
    Primvars(const ParamList& params, int nColor);

    struct Var {
        std::string name;
        TypeDecl decl;
        int size = 1;  ///< floats per element (components x array size)
        std::vector<float> values;
        std::vector<std::string> strings;
    };
    std::vector<Var> vars;

    bool empty() const { return vars.empty(); }
    const Var* find(const std::string& name) const;
    bool has(const std::string& name) const { return find(name) != nullptr; }

    /// Writes every variable at the grid's vertices (stencils[i] for vertex i): s, t, st, Cs,
    /// Os and N to their own members, the rest to grid.vars.
    void apply(const std::vector<Stencil>& stencils, DicedGrid& grid) const;
};

/// Default texture coordinates from TextureCoordinates: bilinear in (u, v).
void defaultTextureCoordinates(const float coords[8], DicedGrid& grid);

}  // namespace reyes
