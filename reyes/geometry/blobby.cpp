// Blobby (RISpec 3.2 §5.7): implicit surfaces of blended blobs. Every sample has the same code;
// its floats move the blobs.
#include "reyes/blobby.h"

#include "reyes/geometry/geometry.h"
#include "reyes/primvars.h"

namespace reyes {

void buildBlobby(GeometrySink& sink, const GeometrySamples& samples) {
    const Request& first = samples.first();
    BlobbyInput in;
    in.nleaf = samples.arg("nleaf").i;
    in.code = samples.arg("code").ints;
    in.strings = samples.arg("strings").strings;
    const std::vector<float>& floats = samples.arg("floats").floats;
    for (size_t k = 0; k < samples.count(); ++k) {
        if (samples.arg("code", k).ints != in.code ||
            samples.arg("floats", k).floats.size() != floats.size()) {
            sink.warnOnce(
                "Blobby: the samples of a motion block differ in their code; using the first");
            in.floats = {floats};
            break;
        }
        in.floats.push_back(samples.arg("floats", k).floats);
    }
    in.keyTimes = in.floats.size() == samples.count() ? samples.times() : std::vector<float>{0.0f};
    in.primvars = std::make_shared<Primvars>(first.params, sink.colorSamples());
    sink.setLocation(first.loc);
    std::vector<std::string> warnings;
    auto factory = makeBlobby(std::move(in), warnings);
    for (const std::string& w : warnings) sink.warnOnce(w);
    sink.add(std::move(factory));
}

}  // namespace reyes
