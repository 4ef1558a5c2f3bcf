// photonmap: what a photon map file holds (Hider "photon" writes them; book §4.3.3).
//   photonmap info FILE...            photons, lights' emission, bounds, flux, bounces
//   photonmap dump [--limit N] FILE   one photon a line: P, power, dir, N, bounces
//   photonmap estimate FILE X Y Z NX NY NZ [N_p]   the irradiance estimate there
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "icache/photon_map.h"

namespace {

int usage() {
    std::fprintf(stderr,
                 "usage: photonmap info FILE...\n"
                 "       photonmap dump [--limit N] FILE\n"
                 "       photonmap estimate FILE X Y Z NX NY NZ [PHOTONS]\n");
    return 2;
}

bool load(const std::string& path, icache::PhotonMap& map) {
    std::string why;
    if (map.load(path, &why)) return true;
    std::fprintf(stderr, "photonmap: %s\n", why.c_str());
    return false;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) return usage();
    const std::string command = argv[1];
    if (command == "info") {
        int status = 0;
        for (int a = 2; a < argc; ++a) {
            icache::PhotonMap map;
            if (!load(argv[a], map)) {
                status = 1;
                continue;
            }
            std::map<uint32_t, size_t> byBounces;
            for (size_t i = 0; i < map.size(); ++i) ++byBounces[map.photon(i).bounces];
            const icache::Vec3 lo = map.lower(), hi = map.upper(), flux = map.totalPower();
            std::printf("%s\n  photons      %zu (of %llu emitted)\n", argv[a], map.size(),
                        static_cast<unsigned long long>(map.emitted));
            std::printf("  bounds       [%g %g %g] - [%g %g %g]\n", lo.x, lo.y, lo.z, hi.x, hi.y,
                        hi.z);
            std::printf("  flux         %g %g %g\n", flux.x, flux.y, flux.z);
            std::printf("  memory       %.1f MiB\n", double(map.memoryBytes()) / (1024.0 * 1024.0));
            std::printf("  bounces      ");
            for (const auto& [b, n] : byBounces) std::printf("%u: %zu  ", b, n);
            std::printf("\n");
        }
        return status;
    }
    if (command == "dump") {
        long limit = -1;
        int a = 2;
        if (a + 1 < argc && std::string(argv[a]) == "--limit") {
            limit = std::strtol(argv[a + 1], nullptr, 10);
            a += 2;
        }
        if (a >= argc) return usage();
        icache::PhotonMap map;
        if (!load(argv[a], map)) return 1;
        std::printf("# x y z  power r g b  dir x y z  normal x y z  bounces\n");
        for (size_t i = 0; i < map.size() && (limit < 0 || long(i) < limit); ++i) {
            const icache::Photon& p = map.photon(i);
            std::printf("%g %g %g  %g %g %g  %g %g %g  %g %g %g  %u\n", p.P.x, p.P.y, p.P.z,
                        p.power.x, p.power.y, p.power.z, p.dir.x, p.dir.y, p.dir.z, p.N.x, p.N.y,
                        p.N.z, p.bounces);
        }
        return 0;
    }
    if (command == "estimate") {
        if (argc < 9) return usage();
        icache::PhotonMap map;
        if (!load(argv[2], map)) return 1;
        float v[6];
        for (int k = 0; k < 6; ++k) v[k] = std::strtof(argv[3 + k], nullptr);
        icache::EstimateRequest req;
        if (argc > 9) req.count = std::max(1, std::atoi(argv[9]));
        const icache::Estimate e = map.estimate(
            icache::Vec3(v[0], v[1], v[2]), glm::normalize(icache::Vec3(v[3], v[4], v[5])), req);
        std::printf("E %g %g %g  indirect %g %g %g  radius %g  photons %d\n", e.E.x, e.E.y, e.E.z,
                    e.indirect.x, e.indirect.y, e.indirect.z, e.radius, e.photons);
        return 0;
    }
    return usage();
}
