#include "planner/plan_output.h"

#include <algorithm>

#include "core/atomic_file.h"
#include "core/image.h"
#include "core/ply_io.h"

namespace offsite {

double ReconstructabilityColourT(double h, double threshold) {
  return std::clamp(h / (2.0 * threshold), 0.0, 1.0);
}

std::vector<std::string> WritePlanOutputs(const std::string& dir, const PlanResult& r,
                                          const Json& context) {
  MakeDirectories(dir);
  std::vector<std::string> files;
  const std::string& method = r.planner;

  // views.json and path.json carry nothing that changes between runs of the same seed.
  WriteViewsJson(dir + "/views.json", r.views,
                 Json{{"planner", method}, {"seed", r.options.seed}});
  files.push_back("views.json");
  WritePathJson(dir + "/path.json", r.tour.path,
                Json{{"planner", method}, {"tour_cost", r.tour.tour_cost}});
  files.push_back("path.json");

  PointCloud samples;
  for (size_t s = 0; s < r.sampling.samples.size(); ++s) {
    const SurfaceSample& x = r.sampling.samples[s];
    samples.points.push_back(x.position);
    samples.normals.push_back(x.normal.cast<float>());
    const double h = s < r.sample_h.size() ? r.sample_h[s] : 0.0;
    Eigen::Matrix<uint8_t, 3, 1> c;
    Colormap(ReconstructabilityColourT(h, r.threshold), c.data());
    samples.colors.push_back(c);
    samples.scalars["h"].push_back(static_cast<float>(h));
    samples.scalars["floor"].push_back(
        static_cast<float>(s < r.sample_floor.size() ? r.sample_floor[s] : 0.0));
    samples.scalars["label"].push_back(static_cast<float>(static_cast<int>(x.label)));
    samples.scalars["building"].push_back(static_cast<float>(x.building_id));
  }
  WritePointCloudPly(dir + "/samples.ply", samples);
  files.push_back("samples.ply");

  PointCloud views;
  for (const View& v : r.views) {
    views.points.push_back(v.position);
    views.normals.push_back(v.Direction().cast<float>());
    Eigen::Matrix<uint8_t, 3, 1> c;
    Colormap(ReconstructabilityColourT(v.redundancy, r.threshold), c.data());
    views.colors.push_back(c);
    views.scalars["redundancy"].push_back(static_cast<float>(v.redundancy));
    views.scalars["id"].push_back(static_cast<float>(v.id));
    views.scalars["sample_id"].push_back(static_cast<float>(v.sample_id));
  }
  WritePointCloudPly(dir + "/views.ply", views);
  files.push_back("views.ply");

  Json plan = Provenance(1);
  for (auto it = context.begin(); it != context.end(); ++it) plan[it.key()] = it.value();
  const Json body = r.ToJson();
  for (auto it = body.begin(); it != body.end(); ++it) plan[it.key()] = it.value();
  files.push_back("plan.json");
  plan["files"] = files;
  plan["created_utc"] = UtcTimestamp();
  WriteJsonFile(dir + "/plan.json", plan);
  return files;
}

}  // namespace offsite
