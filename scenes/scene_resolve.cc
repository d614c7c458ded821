// Finding a scene's configuration from a name or a path.
#include <cstdlib>
#include <filesystem>

#include "core/error.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace fs = std::filesystem;

SceneConfig ResolveScene(const std::string& arg) {
  OFFSITE_REQUIRE(!arg.empty(), "scene: empty scene argument");
  std::vector<fs::path> candidates;
  const fs::path p(arg);
  if (fs::is_regular_file(p) && p.extension() == ".json") return ReadSceneConfig(arg);
  if (fs::is_directory(p) && fs::is_regular_file(p / "scene.json"))
    return ReadSceneConfig((p / "scene.json").string());
  if (fs::is_regular_file(p)) {
    // A bare mesh file: default configuration, ROI = mesh bounds.
    SceneConfig c;
    c.name = p.stem().string();
    c.dir = fs::absolute(p).parent_path().string();
    c.mesh_path = fs::absolute(p).string();
    return c;
  }
  if (const char* env = std::getenv("OFFSITE_SCENES")) candidates.push_back(fs::path(env) / arg);
#ifdef OFFSITE_SCENES_DIR
  candidates.push_back(fs::path(OFFSITE_SCENES_DIR) / arg);
#endif
  for (const auto& c : candidates)
    if (fs::is_regular_file(c / "scene.json")) return ReadSceneConfig((c / "scene.json").string());
  throw Error(fmt::format(
      "scene '{}': not a scene name (no scenes/{}/scene.json), a scene.json, or a mesh file",
      arg, arg));
}

}  // namespace offsite
