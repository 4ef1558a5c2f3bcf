// Patch and PatchMesh (RISpec 3.2 §5.2): bilinear and bicubic patch meshes in the current
// Basis, every sample's control points a key.
#include "reyes/patches.h"

#include "reyes/geometry/geometry.h"
#include "reyes/primvars.h"

namespace reyes {

void buildPatchMesh(GeometrySink& sink, const GeometrySamples& samples) {
    const Request& first = samples.first();
    PatchMeshInput in;
    in.bicubic = samples.arg("type").s == "bicubic";
    if (samples.name() == "Patch") {
        in.nu = in.nv = in.bicubic ? 4 : 2;
    } else {
        in.nu = samples.arg("nu").i;
        in.uperiodic = samples.arg("uwrap").s == "periodic";
        in.nv = samples.arg("nv").i;
        in.vperiodic = samples.arg("vwrap").s == "periodic";
    }
    const Attributes& at = sink.attributes();
    in.ubasis = at.ubasis;
    in.vbasis = at.vbasis;
    in.ustep = at.ustep;
    in.vstep = at.vstep;
    for (const Request& r : samples.all()) in.points.push_back(patchPoints(r.params, in.nu, in.nv));
    in.keyTimes = samples.times();
    in.primvars = std::make_shared<Primvars>(first.params, sink.colorSamples());
    sink.setLocation(first.loc);
    sink.add(makePatchMesh(std::move(in)));
}

}  // namespace reyes
