#include "mvs/consistency_filter.h"

#include <atomic>
#include <cmath>

#include "core/error.h"
#include "core/parallel.h"

namespace offsite {

void FilterDepthMap(const DepthView& ref, const std::vector<DepthView>& others,
                    const ConsistencyFilterOptions& o, ImageF32* depth_out,
                    ImageF32* normal_out, FilterStats* stats) {
  OFFSITE_CHECK(o.Check(), "invalid ConsistencyFilterOptions");
  const int w = ref.depth->width, h = ref.depth->height;
  OFFSITE_CHECK(w == ref.camera.width && h == ref.camera.height, "depth map size differs from camera");
  *depth_out = ImageF32(w, h, 1, 0.f);
  *normal_out = ImageF32(w, h, 3, 0.f);
  const PinholeCamera& rc = ref.camera;
  const Eigen::Isometry3d ref_world_from_cam = ref.cam_from_world.inverse();
  struct Other {
    const DepthView* v;
    Eigen::Isometry3d other_from_ref;  // camera to camera
    Eigen::Isometry3d ref_from_other;
    Eigen::Matrix3d rot;
  };
  std::vector<Other> os;
  for (const DepthView& v : others) {
    OFFSITE_CHECK(v.depth->width == v.camera.width && v.depth->height == v.camera.height,
                  "depth map size differs from camera");
    const Eigen::Isometry3d t = v.cam_from_world * ref_world_from_cam;
    os.push_back({&v, t, t.inverse(), t.linear()});
  }
  const double cos_max = std::cos(o.max_normal_error_deg * 3.14159265358979323846 / 180.0);
  const double max_reproj_sq = o.max_reproj_error_px * o.max_reproj_error_px;
  std::atomic<size_t> input{0}, kept{0};
  ParallelFor(static_cast<size_t>(h), 0, 8, [&](size_t begin, size_t end) {
    size_t in = 0, kp = 0;
    for (int y = static_cast<int>(begin); y < static_cast<int>(end); ++y)
      for (int x = 0; x < w; ++x) {
        const float d = ref.depth->At(x, y);
        if (!(d > 0)) continue;
        ++in;
        const Eigen::Vector3d p = rc.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5)) * d;
        const Eigen::Vector3d n(ref.normal->At(x, y, 0), ref.normal->At(x, y, 1),
                                ref.normal->At(x, y, 2));
        int agree = 0;
        for (const Other& other : os) {
          const DepthView& v = *other.v;
          const Eigen::Vector3d q = other.other_from_ref * p;
          if (q.z() <= 0) continue;
          const Eigen::Vector2d uv = v.camera.Project(q);
          if (!v.camera.InImage(uv)) continue;
          const int qx = static_cast<int>(uv.x()), qy = static_cast<int>(uv.y());
          const float dq = v.depth->At(qx, qy);
          if (!(dq > 0)) continue;
          if (std::abs(q.z() - dq) > o.max_relative_depth_error * dq) continue;
          // Back from the other view's own estimate into the reference.
          const Eigen::Vector3d q2 = v.camera.Unproject(Eigen::Vector2d(qx + 0.5, qy + 0.5)) * dq;
          const Eigen::Vector3d p2 = other.ref_from_other * q2;
          if (p2.z() <= 0) continue;
          const Eigen::Vector2d back = rc.Project(p2);
          const double ex = back.x() - (x + 0.5), ey = back.y() - (y + 0.5);
          if (ex * ex + ey * ey > max_reproj_sq) continue;
          const Eigen::Vector3d nq(v.normal->At(qx, qy, 0), v.normal->At(qx, qy, 1),
                                   v.normal->At(qx, qy, 2));
          if ((other.rot * n).dot(nq) < cos_max) continue;
          if (++agree >= o.min_consistent_views) break;  // enough: the rest cannot change it
        }
        if (agree < o.min_consistent_views) continue;
        ++kp;
        depth_out->At(x, y) = d;
        for (int c = 0; c < 3; ++c) normal_out->At(x, y, c) = ref.normal->At(x, y, c);
      }
    input += in;
    kept += kp;
  });
  if (stats) {
    stats->input = input;
    stats->kept = kept;
  }
}

}  // namespace offsite
