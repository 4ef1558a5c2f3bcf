// The Embree side of raytrace::Scene, shared by its building and its queries. Private.
#pragma once

#include <embree3/rtcore.h>

#include <memory>
#include <vector>

#include "raytrace/scene.h"

namespace raytrace {

struct Scene::Impl {
    struct Prototype {
        std::vector<std::unique_ptr<Mesh>> meshes;  // by geometry id in the prototype scene
        size_t triangles = 0;
    };
    struct Instance {
        uint32_t prototype = 0;
        RTCGeometry geometry = nullptr;
        uint32_t user = kNone;
    };

    Impl();
    ~Impl();
    RTCGeometry makeGeometry(Mesh& m);
    /// Instanced hits' normals come in the instance's object space: to world space.
    void toWorld(Hit& h, float time) const;
    /// The mesh an Embree hit names (instance id kNone or RTC_INVALID_GEOMETRY_ID: none).
    const Mesh* meshOf(unsigned geom, unsigned inst) const {
        if (inst != RTC_INVALID_GEOMETRY_ID && inst != kNone) {
            if (inst >= instances.size() || !instances[inst]) return nullptr;
            const Prototype& p = prototypes[instances[inst]->prototype];
            return geom < p.meshes.size() ? p.meshes[geom].get() : nullptr;
        }
        return geom < meshes.size() ? meshes[geom].get() : nullptr;
    }
    /// The user id hits on it report (an instance's own, where it has one).
    uint32_t userOf(unsigned geom, unsigned inst) const {
        if (inst != RTC_INVALID_GEOMETRY_ID && inst != kNone && inst < instances.size() &&
            instances[inst] && instances[inst]->user != kNone)
            return instances[inst]->user;
        const Mesh* m = meshOf(geom, inst);
        return m ? m->user : kNone;
    }

    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    bool committed = false;
    // By geometry id of the top scene: a mesh or an instance (the other entry is null).
    std::vector<std::unique_ptr<Mesh>> meshes;
    std::vector<std::unique_ptr<Instance>> instances;
    std::vector<Prototype> prototypes;
    std::vector<RTCScene> prototypeScenes;
};

}  // namespace raytrace
