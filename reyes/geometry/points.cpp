// Points (RISpec 3.2 §5.6): discs facing the camera, "width" or "constantwidth" across.
#include "reyes/curves.h"
#include "reyes/geometry/geometry.h"
#include "reyes/primvars.h"

namespace reyes {

void buildPoints(GeometrySink& sink, const GeometrySamples& samples) {
    const ParamList& params = samples.first().params;
    PointsInput in;
    in.P = samples.positions();
    in.keyTimes = samples.times();
    const Param* width = params.find("width");
    if (width && width->isFloat()) in.width = width->floats;
    in.constantWidth = params.getFloat("constantwidth", 1.0f);
    in.primvars = std::make_shared<Primvars>(params, sink.colorSamples());
    sink.setLocation(samples.first().loc);
    sink.add(makePoints(std::move(in)));
}

}  // namespace reyes
