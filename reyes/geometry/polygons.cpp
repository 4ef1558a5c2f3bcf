// Polygon, GeneralPolygon, PointsPolygons, PointsGeneralPolygons (RISpec 3.2 §5.1): one
// polygon mesh each, the first sample's faces with every sample's positions as keys.
#include "reyes/polygons.h"

#include "reyes/geometry/geometry.h"
#include "reyes/primvars.h"

namespace reyes {

void buildPolygons(GeometrySink& sink, const GeometrySamples& samples) {
    const Request& first = samples.first();
    const std::string& name = samples.name();
    std::vector<std::vector<std::vector<int>>> faces;
    if (name == "Polygon") {
        std::vector<int> loop(positionsOf(first.params).size());
        for (size_t i = 0; i < loop.size(); ++i) loop[i] = int(i);
        faces.push_back({loop});
    } else if (name == "GeneralPolygon") {
        std::vector<std::vector<int>> loops;
        int next = 0;
        for (int nv : samples.arg("nvertices").ints) {
            std::vector<int> loop;
            for (int k = 0; k < nv; ++k) loop.push_back(next++);
            loops.push_back(loop);
        }
        faces.push_back(loops);
    } else if (name == "PointsPolygons") {
        const std::vector<int>& vertices = samples.arg("vertices").ints;
        size_t at = 0;
        for (int nv : samples.arg("nvertices").ints) {
            faces.push_back(
                {std::vector<int>(vertices.begin() + long(at), vertices.begin() + long(at) + nv)});
            at += size_t(nv);
        }
    } else {
        const std::vector<int>& nvertices = samples.arg("nvertices").ints;
        const std::vector<int>& vertices = samples.arg("vertices").ints;
        size_t loopAt = 0, vertAt = 0;
        for (int nl : samples.arg("nloops").ints) {
            std::vector<std::vector<int>> loops;
            for (int l = 0; l < nl; ++l) {
                int nv = nvertices[loopAt++];
                loops.emplace_back(vertices.begin() + long(vertAt),
                                   vertices.begin() + long(vertAt) + nv);
                vertAt += size_t(nv);
            }
            faces.push_back(loops);
        }
    }
    PolygonMeshInput mesh;
    mesh.faces = std::move(faces);
    mesh.P = samples.positions();
    mesh.keyTimes = samples.times();
    mesh.primvars = std::make_shared<Primvars>(first.params, sink.colorSamples());
    sink.setLocation(first.loc);
    sink.add(makePolygonMesh(std::move(mesh)));
}

}  // namespace reyes
