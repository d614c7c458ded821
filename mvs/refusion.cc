#include "mvs/refusion.h"

#include <tbb/global_control.h>

#include <filesystem>
#include <map>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/image.h"
#include "core/parallel.h"
#include "core/ply_io.h"
#include "core/progress.h"
#include "core/stopwatch.h"
#include "mvs/lru_cache.h"
#include "mvs/mvs_dataset.h"
#include "mvs/mvs_pipeline.h"

namespace offsite {

namespace fs = std::filesystem;

namespace {

struct FolderRun {
  std::string render_dir;
  int max_image_size_px = 0;
  size_t cache_bytes = 0;
  FusionOptions fusion;
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> check_views;  // per view, by name
};

FolderRun ReadFolderRun(const std::string& mvs_dir) {
  const std::string path = mvs_dir + "/mvs.json";
  OFFSITE_REQUIRE(fs::exists(path), "{}: not found (give a folder `offsite mvs` wrote)", path);
  const Json j = ReadJsonFile(path);
  FolderRun r;
  try {
    r.render_dir = j.at("render_dir").get<std::string>();
    const Json& o = j.at("options");
    r.max_image_size_px = o.at("max_image_size_px").get<int>();
    r.cache_bytes = static_cast<size_t>(o.at("cache_mb").get<int>()) << 20;
    r.fusion = FusionOptions::FromJson(o.at("fusion"), path + ": options.fusion", FusionOptions());
    for (const Json& im : j.at("images")) {
      r.names.push_back(im.at("name").get<std::string>());
      OFFSITE_REQUIRE(im.contains("check_views"),
                      "{}: image {} has no check_views (written by an older offsite mvs: run it "
                      "again)", path, r.names.back());
      r.check_views.push_back(im.at("check_views").get<std::vector<std::string>>());
    }
  } catch (const Json::exception& e) {
    throw Error(fmt::format("{}: not an offsite mvs.json: {}", path, e.what()));
  }
  return r;
}

}  // namespace

FusionOptions FolderFusionOptions(const std::string& mvs_dir) {
  return ReadFolderRun(mvs_dir).fusion;
}

Json RefusionResult::ToJson() const {
  Json j = Provenance(1);
  j["mvs_dir"] = mvs_dir;
  j["render_dir"] = render_dir;
  j["fusion"] = options.ToJson();
  j["num_views"] = num_views;
  j["views_with_depth"] = views_with_depth;
  j["resolution"] = {width, height};
  j["counts"] = {{"fused_points", fused_points},
                 {"fusion_clusters", clusters},
                 {"fusion_dropped_few_views", dropped_few_views},
                 {"pixels_fused", pixels_fused}};
  j["timings_s"] = {{"total", time_s}};
  j["memory"] = {{"peak_rss_mb", peak_rss_mb}};
  return j;
}

RefusionResult RefuseMvsFolder(const std::string& mvs_dir, const FusionOptions& options,
                               const std::string& out_dir, int threads) {
  OFFSITE_REQUIRE(options.Check(), "fuse: invalid fusion options");
  const Stopwatch watch;
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, ResolveThreads(threads));
  const FolderRun run = ReadFolderRun(mvs_dir);
  const MvsDataset d = ReadMvsDataset(run.render_dir, run.max_image_size_px);
  const int n = static_cast<int>(d.views.size());
  OFFSITE_REQUIRE(static_cast<int>(run.names.size()) == n,
                  "{}/mvs.json: {} images, but the render folder {} has {}", mvs_dir,
                  run.names.size(), run.render_dir, n);
  std::map<std::string, int> index;
  for (int i = 0; i < n; ++i) {
    OFFSITE_REQUIRE(d.views[i].name == run.names[i],
                    "{}/mvs.json: image {} is {}, the render folder's is {}", mvs_dir, i,
                    run.names[i], d.views[i].name);
    index[d.views[i].name] = i;
  }
  // The maps present (a view without sources has none), checked before anything is written.
  auto pfm = [&](const char* kind, int i) { return FilteredMapPath(mvs_dir, kind, d.views[i].stem); };
  std::vector<char> has_depth(n, 0);
  RefusionResult res;
  for (int i = 0; i < n; ++i) {
    has_depth[i] = fs::exists(pfm("depth", i));
    OFFSITE_REQUIRE(!has_depth[i] || fs::exists(pfm("normal", i)), "{}: missing (its depth map is there)",
                    pfm("normal", i));
    res.views_with_depth += has_depth[i];
  }
  std::vector<std::vector<int>> check(n);
  for (int i = 0; i < n; ++i)
    for (const std::string& name : run.check_views[i]) {
      auto it = index.find(name);
      OFFSITE_REQUIRE(it != index.end(), "{}/mvs.json: check view {} of {} is not a render view",
                      mvs_dir, name, run.names[i]);
      OFFSITE_REQUIRE(has_depth[it->second], "{}: missing (a check view of {})",
                      pfm("depth", it->second), run.names[i]);
      check[i].push_back(it->second);
    }

  LruCache<DepthNormalMaps> maps(
      run.cache_bytes / 2,
      [&](int i) {
        std::shared_ptr<const DepthNormalMaps> m = ReadFilteredMaps(mvs_dir, d.views[i].stem);
        OFFSITE_REQUIRE(m->depth.width == d.camera.width && m->depth.height == d.camera.height &&
                            m->normal.width == d.camera.width && m->normal.channels == 3,
                        "{}: {} x {}, not the working resolution {} x {}", pfm("depth", i),
                        m->depth.width, m->depth.height, d.camera.width, d.camera.height);
        return m;
      },
      [](const DepthNormalMaps& m) { return m.Bytes(); });
  LruCache<ImageRgb8> images(
      run.cache_bytes / 4,
      [&](int i) { return std::make_shared<const ImageRgb8>(LoadViewImage(d, d.views[i])); },
      [](const ImageRgb8& im) { return im.data.size(); });

  MakeDirectories(out_dir);
  FusionResult fused;
  {
    Progress progress("fuse", n);
    fused = FuseDepthMaps(
        n, NeighboursBothWays(check),
        [&](int i) {
          if (!has_depth[i]) return MakeFusionView(d.camera, d.views[i].cam_from_world, nullptr, nullptr);
          return MakeFusionView(d.camera, d.views[i].cam_from_world, maps.Get(i), images.Get(i));
        },
        options, [&](int) { progress.Add(); });
  }
  WritePointCloudPly(out_dir + "/fused.ply", fused.cloud);
  res.mvs_dir = mvs_dir;
  res.render_dir = run.render_dir;
  res.options = options;
  res.num_views = n;
  res.width = d.camera.width;
  res.height = d.camera.height;
  res.fused_points = fused.cloud.size();
  res.clusters = fused.clusters;
  res.dropped_few_views = fused.dropped_few_views;
  res.pixels_fused = fused.pixels_fused;
  res.time_s = watch.ElapsedS();
  res.peak_rss_mb = static_cast<double>(PeakRssBytes()) / (1024.0 * 1024.0);
  WriteJsonFile(out_dir + "/fuse.json", res.ToJson());
  return res;
}

}  // namespace offsite
