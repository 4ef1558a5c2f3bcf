// obj2rib: Wavefront OBJ (+ MTL) to RIB: one PointsPolygons per material, coloured by the
// material's diffuse colour (Kd), with the OBJ's normals and texture coordinates as vertex
// primitive variables (each distinct v/vt/vn triple becomes one RIB vertex).
//
//   obj2rib [--surface NAME [--param "TOKEN" VALUE]...] scene.obj > scene.rib
// Errors name the file and line; exit status 1 on a file that cannot be read or parsed.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

namespace {

struct Material {
    float kd[3] = {0.8f, 0.8f, 0.8f};
};

struct Mesh {
    std::vector<int> nverts, verts;
    std::map<std::tuple<int, int, int>, int> index;  // (v, vt, vn) -> RIB vertex
    std::vector<std::tuple<int, int, int>> keys;
};

[[noreturn]] void fail(const std::string& file, int line, const std::string& what) {
    std::fprintf(stderr, "%s:%d: error: %s\n", file.c_str(), line, what.c_str());
    std::exit(1);
}

std::string dirOf(const std::string& path) {
    size_t slash = path.rfind('/');
    return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

void readMtl(const std::string& path, std::map<std::string, Material>& out) {
    std::ifstream in(path);
    if (!in) {
        std::fprintf(stderr, "obj2rib: warning: cannot read %s; materials default to grey\n", path.c_str());
        return;
    }
    std::string line, current;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        std::istringstream s(line);
        std::string key;
        if (!(s >> key)) continue;
        if (key == "newmtl") {
            s >> current;
            out[current];
        } else if (key == "Kd" && !current.empty()) {
            Material& m = out[current];
            if (!(s >> m.kd[0] >> m.kd[1] >> m.kd[2])) fail(path, n, "Kd needs three numbers");
        }
    }
}

// An OBJ index (1-based, or negative: from the end) to 0-based; -1 when absent.
int resolve(const std::string& token, size_t count, const std::string& file, int line) {
    if (token.empty()) return -1;
    char* end = nullptr;
    long v = std::strtol(token.c_str(), &end, 10);
    if (!end || *end || v == 0) fail(file, line, "bad index \"" + token + "\"");
    long i = v > 0 ? v - 1 : long(count) + v;
    if (i < 0 || size_t(i) >= count) fail(file, line, "index " + token + " out of range");
    return int(i);
}

}  // namespace

int main(int argc, char** argv) {
    std::string objPath, surface;
    std::vector<std::pair<std::string, std::string>> params;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--surface" && i + 1 < argc) surface = argv[++i];
        else if (a == "--param" && i + 2 < argc) {
            params.push_back({argv[i + 1], argv[i + 2]});
            i += 2;
        } else if (objPath.empty() && a[0] != '-') objPath = a;
        else {
            std::fprintf(stderr, "usage: obj2rib [--surface NAME [--param \"TOKEN\" VALUE]...] scene.obj > scene.rib\n");
            return 2;
        }
    }
    if (objPath.empty()) {
        std::fprintf(stderr, "usage: obj2rib [--surface NAME [--param \"TOKEN\" VALUE]...] scene.obj > scene.rib\n");
        return 2;
    }
    std::ifstream in(objPath);
    if (!in) {
        std::fprintf(stderr, "obj2rib: cannot read %s\n", objPath.c_str());
        return 1;
    }
    std::vector<float> v, vt, vn;
    std::map<std::string, Material> materials;
    std::map<std::string, Mesh> meshes;
    std::vector<std::string> order;
    std::string material = "default";
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::istringstream s(line);
        std::string key;
        if (!(s >> key) || key[0] == '#') continue;
        if (key == "v" || key == "vn") {
            float x, y, z;
            if (!(s >> x >> y >> z)) fail(objPath, n, key + " needs three numbers");
            auto& dst = key == "v" ? v : vn;
            dst.insert(dst.end(), {x, y, z});
        } else if (key == "vt") {
            float a, b = 0;
            if (!(s >> a)) fail(objPath, n, "vt needs a number");
            s >> b;
            vt.insert(vt.end(), {a, b});
        } else if (key == "mtllib") {
            std::string name;
            s >> name;
            readMtl(dirOf(objPath) + name, materials);
        } else if (key == "usemtl") {
            s >> material;
        } else if (key == "f") {
            Mesh& m = meshes[material];
            if (m.nverts.empty() && m.keys.empty()) order.push_back(material);
            int count = 0;
            for (std::string corner; s >> corner;) {
                std::string parts[3];
                size_t p = 0;
                for (char c : corner) {
                    if (c == '/') {
                        if (++p > 2) fail(objPath, n, "bad face corner \"" + corner + "\"");
                    } else {
                        parts[p] += c;
                    }
                }
                auto key3 = std::make_tuple(resolve(parts[0], v.size() / 3, objPath, n),
                                            resolve(parts[1], vt.size() / 2, objPath, n),
                                            resolve(parts[2], vn.size() / 3, objPath, n));
                if (std::get<0>(key3) < 0) fail(objPath, n, "a face corner needs a vertex");
                auto [it, fresh] = m.index.emplace(key3, int(m.keys.size()));
                if (fresh) m.keys.push_back(key3);
                m.verts.push_back(it->second);
                ++count;
            }
            if (count < 3) fail(objPath, n, "a face needs three corners");
            m.nverts.push_back(count);
        }
    }
    std::printf("##RenderMan RIB\n# %s, converted by obj2rib\n", objPath.c_str());
    for (const std::string& name : order) {
        const Mesh& m = meshes[name];
        const Material mat = materials.count(name) ? materials[name] : Material{};
        std::printf("AttributeBegin\n  Attribute \"identifier\" \"name\" [\"%s\"]\n", name.c_str());
        std::printf("  Color [%g %g %g]\n", mat.kd[0], mat.kd[1], mat.kd[2]);
        if (!surface.empty()) {
            std::printf("  Surface \"%s\"", surface.c_str());
            for (const auto& [token, value] : params) std::printf(" \"%s\" [%s]", token.c_str(), value.c_str());
            std::printf("\n");
        }
        // OBJ faces wind counter-clockwise in a right-handed space.
        std::printf("  ReverseOrientation\n  PointsPolygons [");
        for (int c : m.nverts) std::printf("%d ", c);
        std::printf("]\n  [");
        for (int i : m.verts) std::printf("%d ", i);
        std::printf("]\n  \"P\" [");
        for (const auto& k : m.keys) {
            int i = std::get<0>(k);
            std::printf("%g %g %g ", v[3 * size_t(i)], v[3 * size_t(i) + 1], v[3 * size_t(i) + 2]);
        }
        std::printf("]\n");
        bool normals = true, uvs = true;
        for (const auto& k : m.keys) {
            normals = normals && std::get<2>(k) >= 0;
            uvs = uvs && std::get<1>(k) >= 0;
        }
        if (normals) {
            std::printf("  \"N\" [");
            for (const auto& k : m.keys) {
                int i = std::get<2>(k);
                std::printf("%g %g %g ", vn[3 * size_t(i)], vn[3 * size_t(i) + 1], vn[3 * size_t(i) + 2]);
            }
            std::printf("]\n");
        }
        if (uvs) {
            std::printf("  \"st\" [");
            for (const auto& k : m.keys) {
                int i = std::get<1>(k);
                std::printf("%g %g ", vt[2 * size_t(i)], 1 - vt[2 * size_t(i) + 1]);
            }
            std::printf("]\n");
        }
        std::printf("AttributeEnd\n");
    }
    return 0;
}
