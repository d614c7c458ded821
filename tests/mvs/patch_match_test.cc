#include <gtest/gtest.h>

#include <filesystem>

#include "mvs/depth_metrics.h"
#include "mvs/mvs_dataset.h"
#include "mvs/patch_match.h"
#include "mvs/photo_consistency.h"
#include "mvs/synthetic_render.h"
#include "mvs/view_selection.h"

namespace offsite {
namespace {

std::string TempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("offsite_mvs_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

TEST(PatchMatch, SyntheticDepthAccuracy) {
  const std::string dir = TempDir("pm");
  SyntheticRenderOptions ro;
  WriteSyntheticRender(dir, ro);
  const MvsDataset d = ReadMvsDataset(dir, 0);
  const ViewSelection sel = SelectViews(d, ViewSelectionOptions());
  PatchMatchOptions po;
  const int levels = PatchMatchLevels(d.camera.width, d.camera.height, po);
  std::vector<GreyPyramid> pyr;
  std::vector<ImageRgb8> rgb;
  for (const auto& v : d.views) {
    rgb.push_back(LoadViewImage(d, v));
    pyr.push_back(MakeGreyPyramid(rgb.back(), levels));
  }
  DepthAccuracy total;
  for (int i : {0, 5}) {
    StereoView ref{&pyr[i], d.camera, d.views[i].cam_from_world};
    std::vector<StereoView> src;
    for (const auto& s : sel.sources[i]) src.push_back({&pyr[s.view], d.camera, d.views[s.view].cam_from_world});
    PatchMatchStats st;
    const DepthNormalMap m = RunPatchMatch(ref, src, sel.depth_min_m[i], sel.depth_max_m[i], po, i, &st);
    const auto gt = LoadGroundTruthDepth(d, d.views[i]);
    ASSERT_TRUE(gt);
    const DepthAccuracy a = CompareDepth(m.depth, *gt, rgb[i], DepthAccuracyOptions());
    std::printf("view %d: %zu sources, range [%.1f, %.1f], levels %d, %.2fs, est %.3f within %.3f (textured %zu/%zu)\n", i,
                src.size(), sel.depth_min_m[i], sel.depth_max_m[i], st.levels, st.time_s, a.EstimatedShare(),
                a.WithinShare(), a.textured, a.visible);
    total.Add(a);
  }
  EXPECT_GT(total.EstimatedShare(), 0.8);
  EXPECT_GT(total.WithinShare(), 0.9);
}

}  // namespace
}  // namespace offsite
