// Finding a scene's configuration from a name or a path.
#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "core/error.h"
#include "scenes/cityjson_io.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace fs = std::filesystem;

std::vector<std::string> SceneSearchDirs() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("OFFSITE_SCENES")) dirs.push_back(env);
#ifdef OFFSITE_SCENES_DIR
  dirs.push_back(OFFSITE_SCENES_DIR);
#endif
  return dirs;
}

std::vector<std::string> ListSceneFiles() {
  std::vector<std::string> files;
  for (const auto& d : SceneSearchDirs()) {
    std::error_code ec;
    if (!fs::is_directory(d, ec)) continue;
    std::vector<std::string> here;
    for (const auto& entry : fs::directory_iterator(d, ec))
      if (fs::is_regular_file(entry.path() / "scene.json"))
        here.push_back((entry.path() / "scene.json").string());
    std::sort(here.begin(), here.end());
    files.insert(files.end(), here.begin(), here.end());
  }
  return files;
}

SceneConfig ResolveScene(const std::string& arg) {
  OFFSITE_REQUIRE(!arg.empty(), "scene: empty scene argument");
  std::vector<fs::path> candidates;
  const fs::path p(arg);
  if (fs::is_regular_file(p) && p.extension() == ".json" && !IsCityJsonFile(arg))
    return ReadSceneConfig(arg);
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
  for (const auto& d : SceneSearchDirs()) candidates.push_back(fs::path(d) / arg);
  for (const auto& c : candidates)
    if (fs::is_regular_file(c / "scene.json")) return ReadSceneConfig((c / "scene.json").string());
  throw Error(fmt::format(
      "scene '{}': not a scene name (no scenes/{}/scene.json), a scene.json, or a mesh file",
      arg, arg));
}

}  // namespace offsite
