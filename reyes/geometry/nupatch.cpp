// NuPatch (RISpec 3.2 §5.2): a non-uniform rational B-spline patch, trimmed by the current
// TrimCurve.
#include "reyes/geometry/geometry.h"
#include "reyes/nurbs.h"
#include "reyes/patches.h"
#include "reyes/primvars.h"

namespace reyes {

void buildNuPatch(GeometrySink& sink, const GeometrySamples& samples) {
    const Request& first = samples.first();
    NuPatchInput in;
    in.nu = samples.arg("nu").i;
    in.uorder = samples.arg("uorder").i;
    in.uknot = samples.arg("uknot").floats;
    in.umin = samples.arg("umin").f;
    in.umax = samples.arg("umax").f;
    in.nv = samples.arg("nv").i;
    in.vorder = samples.arg("vorder").i;
    in.vknot = samples.arg("vknot").floats;
    in.vmin = samples.arg("vmin").f;
    in.vmax = samples.arg("vmax").f;
    if (in.uorder > 16 || in.vorder > 16) {
        sink.diagnostics().report(ErrorCode::Limit, Severity::Error, first.loc,
                                  "NuPatch: orders above 16 are not supported");
        return;
    }
    for (const Request& r : samples.all()) in.points.push_back(patchPoints(r.params, in.nu, in.nv));
    in.keyTimes = samples.times();
    in.primvars = std::make_shared<Primvars>(first.params, sink.colorSamples());
    sink.setLocation(first.loc);
    sink.add(makeNuPatch(std::move(in)));
}

}  // namespace reyes
