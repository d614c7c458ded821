#include "core/ray_caster.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <limits>

#include "core/error.h"

namespace offsite {

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

namespace {

void ErrorCallback(void*, RTCError code, const char* str) {
  // Errors are also returned through rtcGetDeviceError; keep stderr quiet here.
  (void)code;
  (void)str;
}

// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5).
// Computed in double so distances keep sub-0.1 mm precision at kilometre coordinates.
Eigen::Vector3d ClosestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

struct QueryState {
  const RayCaster::Impl* impl;
  Eigen::Vector3d query;
  ClosestPoint* best;
};

bool ClosestPointFunc(RTCPointQueryFunctionArguments* args) {
  auto* state = static_cast<QueryState*>(args->userPtr);
  const auto& f = state->impl->triangles[args->primID];
  const auto& v = state->impl->vertices;
  const Eigen::Vector3d q = ClosestOnTriangle(state->query, v[f[0]].cast<double>(),
                                              v[f[1]].cast<double>(), v[f[2]].cast<double>());
  const double d = (q - state->query).norm();
  if (d < state->best->distance) {
    state->best->distance = d;
    // Embree's radius is float: keep it conservative so no closer triangle is culled.
    args->query->radius = std::nextafter(static_cast<float>(d), 1e30f);
    state->best->point = q;
    state->best->distance = d;
    state->best->triangle = static_cast<int32_t>(args->primID);
    return true;  // the query radius shrank
  }
  return false;
}

}  // namespace

RayCaster::RayCaster(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  OFFSITE_REQUIRE(!mesh.triangles.empty(), "ray caster: mesh has no triangles");
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw Error("ray caster: cannot create an Embree device");
  rtcSetDeviceErrorFunction(impl_->device, ErrorCallback, nullptr);
  impl_->vertices = mesh.vertices;
  impl_->triangles = mesh.triangles;
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Shared buffers: Embree reads our arrays in place. Vertex buffers need 16 bytes of
  // padding past the end for SSE loads, so keep one spare vertex.
  impl_->vertices.push_back(Eigen::Vector3f::Zero());
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                             impl_->vertices.data(), 0, sizeof(Eigen::Vector3f),
                             mesh.vertices.size());
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                             impl_->triangles.data(), 0, sizeof(Eigen::Vector3i),
                             impl_->triangles.size());
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl_->scene);
  const RTCError err = rtcGetDeviceError(impl_->device);
  if (err != RTC_ERROR_NONE)
    throw Error(fmt::format("ray caster: Embree failed to build the scene (error {})",
                            static_cast<int>(err)));
}

RayCaster::~RayCaster() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

size_t RayCaster::num_triangles() const { return impl_->triangles.size(); }

RayHit RayCaster::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir_in,
                            double t_min, double t_max) const {
  const double len = dir_in.norm();
  RayHit out;
  if (!(len > 0)) return out;
  const Eigen::Vector3d dir = dir_in / len;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(origin.x());
  rh.ray.org_y = static_cast<float>(origin.y());
  rh.ray.org_z = static_cast<float>(origin.z());
  rh.ray.dir_x = static_cast<float>(dir.x());
  rh.ray.dir_y = static_cast<float>(dir.y());
  rh.ray.dir_z = static_cast<float>(dir.z());
  rh.ray.tnear = static_cast<float>(t_min);
  rh.ray.tfar = static_cast<float>(std::min(t_max, 1e30));
  rh.ray.mask = 0xFFFFFFFF;
  rh.ray.time = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  out.hit = true;
  out.triangle = static_cast<int32_t>(rh.hit.primID);
  out.u = rh.hit.u;
  out.v = rh.hit.v;
  // Refine t in double precision against the hit triangle's plane.
  const auto& f = impl_->triangles[rh.hit.primID];
  const Eigen::Vector3d a = impl_->vertices[f[0]].cast<double>();
  const Eigen::Vector3d b = impl_->vertices[f[1]].cast<double>();
  const Eigen::Vector3d c = impl_->vertices[f[2]].cast<double>();
  Eigen::Vector3d n = (b - a).cross(c - a);
  const double nlen = n.norm();
  n = nlen > 0 ? Eigen::Vector3d(n / nlen) : Eigen::Vector3d::Zero();
  const double denom = n.dot(dir);
  out.t = std::abs(denom) > 1e-12 ? n.dot(a - origin) / denom : rh.ray.tfar;
  if (!std::isfinite(out.t)) out.t = rh.ray.tfar;
  out.normal = n;
  return out;
}

bool RayCaster::Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir_in,
                         double t_min, double t_max) const {
  const double len = dir_in.norm();
  if (!(len > 0)) return false;
  const Eigen::Vector3d dir = dir_in / len;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = static_cast<float>(origin.x());
  ray.org_y = static_cast<float>(origin.y());
  ray.org_z = static_cast<float>(origin.z());
  ray.dir_x = static_cast<float>(dir.x());
  ray.dir_y = static_cast<float>(dir.y());
  ray.dir_z = static_cast<float>(dir.z());
  ray.tnear = static_cast<float>(t_min);
  ray.tfar = static_cast<float>(std::min(t_max, 1e30));
  ray.mask = 0xFFFFFFFF;
  ray.time = 0;
  ray.flags = 0;
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar < 0;  // Embree sets tfar = -inf on occlusion
}

bool RayCaster::SegmentBlocked(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               double margin_m) const {
  const Eigen::Vector3d d = b - a;
  const double len = d.norm();
  if (len <= 2 * margin_m) return false;
  return Occluded(a, d, margin_m, len - margin_m);
}

ClosestPoint RayCaster::Closest(const Eigen::Vector3d& p, double max_distance_m) const {
  ClosestPoint best;
  best.distance = std::numeric_limits<double>::infinity();
  RTCPointQuery query;
  query.x = static_cast<float>(p.x());
  query.y = static_cast<float>(p.y());
  query.z = static_cast<float>(p.z());
  query.radius = static_cast<float>(std::min(max_distance_m, 1e30));
  query.time = 0;
  best.distance = std::min(max_distance_m, std::numeric_limits<double>::infinity());
  QueryState state{impl_.get(), p, &best};
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(impl_->scene, &query, &context, ClosestPointFunc, &state);
  if (best.triangle < 0) best.distance = std::numeric_limits<double>::infinity();
  return best;
}

}  // namespace offsite
