// The procedural benchmark scenes, standing in for the paper's (whose meshes are not
// available). Each generator is deterministic from its seed (core/random.h) and builds
// ground, walls, roofs, roof details, windows (and a bridge) with labels, building ids
// and base colours, in the local frame (metres, z up, ground at z = 0).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/json_io.h"
#include "core/mesh.h"
#include "core/proxy.h"

namespace offsite {

struct ProceduralScene {
  TriangleMesh mesh;
  Roi roi;                // the generated ground's extent
  int num_buildings = 0;  // building ids are 0 .. num_buildings - 1
};

// Runs generator `name` ("tiny", "ny1", "uk1", "bridge1", "concave1", "concave2", "t1")
// with `seed` and its params object (read strictly; `context` names the file for errors).
ProceduralScene GenerateProceduralScene(const std::string& name, uint64_t seed,
                                        const Json& params, const std::string& context);
std::vector<std::string> ProceduralGeneratorNames();

// The generators themselves (procedural_<name>.cc).
ProceduralScene GenerateTiny(uint64_t seed, const Json& params, const std::string& context);
ProceduralScene GenerateNy1(uint64_t seed, const Json& params, const std::string& context);
ProceduralScene GenerateUk1(uint64_t seed, const Json& params, const std::string& context);
ProceduralScene GenerateBridge1(uint64_t seed, const Json& params, const std::string& context);
ProceduralScene GenerateConcave1(uint64_t seed, const Json& params, const std::string& context);
ProceduralScene GenerateConcave2(uint64_t seed, const Json& params, const std::string& context);
ProceduralScene GenerateT1(uint64_t seed, const Json& params, const std::string& context);

}  // namespace offsite
