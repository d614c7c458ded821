#include "scenes/procedural_scenes.h"

#include <fmt/format.h>

#include "core/error.h"

namespace offsite {
namespace {

using GeneratorFn = ProceduralScene (*)(uint64_t, const Json&, const std::string&);
struct Entry {
  const char* name;
  GeneratorFn fn;
};
// An explicit table (static registration would be dropped from a static library).
const Entry kGenerators[] = {
    {"tiny", GenerateTiny},         {"ny1", GenerateNy1},           {"uk1", GenerateUk1},
    {"bridge1", GenerateBridge1},   {"concave1", GenerateConcave1}, {"concave2", GenerateConcave2},
    {"t1", GenerateT1},
};

}  // namespace

ProceduralScene GenerateProceduralScene(const std::string& name, uint64_t seed,
                                        const Json& params, const std::string& context) {
  OFFSITE_REQUIRE(params.is_object(), "{}: generator params must be an object", context);
  for (const auto& e : kGenerators)
    if (name == e.name) return e.fn(seed, params, context + ": generator " + name);
  std::string known;
  for (const auto& e : kGenerators) known += std::string(known.empty() ? "" : ", ") + e.name;
  throw Error(fmt::format("{}: unknown generator \"{}\" (known: {})", context, name, known));
}

std::vector<std::string> ProceduralGeneratorNames() {
  std::vector<std::string> names;
  for (const auto& e : kGenerators) names.push_back(e.name);
  return names;
}

}  // namespace offsite
