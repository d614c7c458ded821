#include "mvs/mvs_dataset.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

#include <spdlog/spdlog.h>

#include "core/atomic_file.h"
#include "core/colmap_io.h"
#include "core/error.h"
#include "core/json_io.h"

namespace offsite {

namespace fs = std::filesystem;

PinholeCamera ScaledCamera(const PinholeCamera& camera, int max_size_px) {
  const int longer = std::max(camera.width, camera.height);
  if (max_size_px <= 0 || longer <= max_size_px) return camera;
  const double s = static_cast<double>(max_size_px) / longer;
  return CameraAtSize(camera, std::max(1, static_cast<int>(std::lround(camera.width * s))),
                      std::max(1, static_cast<int>(std::lround(camera.height * s))));
}

PinholeCamera CameraAtSize(const PinholeCamera& camera, int width, int height) {
  PinholeCamera c = camera;
  c.width = width;
  c.height = height;
  // Continuous pixel coordinates scale per axis (pixel i covers [i, i + 1)).
  const double sx = static_cast<double>(width) / camera.width;
  const double sy = static_cast<double>(height) / camera.height;
  c.fx = camera.fx * sx;
  c.cx = camera.cx * sx;
  c.fy = camera.fy * sy;
  c.cy = camera.cy * sy;
  return c;
}

bool ReadImageFileSize(const std::string& path, int* width, int* height) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  unsigned char head[24];
  if (!in.read(reinterpret_cast<char*>(head), sizeof(head))) return false;
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (std::memcmp(head, kPng, 8) == 0 && std::memcmp(head + 12, "IHDR", 4) == 0) {
    *width = (head[16] << 24) | (head[17] << 16) | (head[18] << 8) | head[19];
    *height = (head[20] << 24) | (head[21] << 16) | (head[22] << 8) | head[23];
    return true;
  }
  if (head[0] == 0xFF && head[1] == 0xD8) {  // JPEG: walk the markers to a SOFn
    in.clear();
    in.seekg(2);
    for (;;) {
      unsigned char m[4];
      if (!in.read(reinterpret_cast<char*>(m), 2)) return false;
      if (m[0] != 0xFF) return false;
      while (m[1] == 0xFF) {
        if (!in.read(reinterpret_cast<char*>(m + 1), 1)) return false;
      }
      const unsigned char marker = m[1];
      if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) continue;
      if (!in.read(reinterpret_cast<char*>(m), 2)) return false;
      const int length = (m[0] << 8) | m[1];
      if (length < 2) return false;
      const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
                       marker != 0xCC;
      if (sof) {
        unsigned char s[5];
        if (!in.read(reinterpret_cast<char*>(s), 5)) return false;
        *height = (s[1] << 8) | s[2];
        *width = (s[3] << 8) | s[4];
        return true;
      }
      in.seekg(length - 2, std::ios::cur);
      if (!in) return false;
    }
  }
  return false;
}

namespace {

std::optional<Eigen::AlignedBox3d> BoundsFromJson(const Json& j) {
  // Accepts {"min": [x, y, z], "max": [x, y, z]}.
  if (!j.is_object() || !j.contains("min") || !j.contains("max")) return std::nullopt;
  const Json& lo = j.at("min");
  const Json& hi = j.at("max");
  if (!lo.is_array() || !hi.is_array() || lo.size() != 3 || hi.size() != 3) return std::nullopt;
  Eigen::AlignedBox3d box;
  for (int k = 0; k < 3; ++k) {
    if (!lo[k].is_number() || !hi[k].is_number()) return std::nullopt;
    box.min()[k] = lo[k].get<double>();
    box.max()[k] = hi[k].get<double>();
  }
  if (!box.min().allFinite() || !box.max().allFinite() || (box.max().array() < box.min().array()).any())
    return std::nullopt;
  return box;
}

// render.json is the renderer's file: only the scene bounds are read from it, under any of
// the names a writer may use, and nothing else is interpreted.
std::optional<Eigen::AlignedBox3d> ReadRenderBounds(const std::string& path) {
  if (!FileExists(path)) return std::nullopt;
  const Json j = ReadJsonFile(path);
  if (!j.is_object()) ThrowFileError(path, "expected a JSON object");
  for (const char* key : {"scene_bounds", "bounds", "scene_bounds_m"}) {
    if (j.contains(key)) {
      auto box = BoundsFromJson(j.at(key));
      if (!box) ThrowFileError(path, std::string("\"") + key + "\" is not {\"min\": [x,y,z], \"max\": [x,y,z]}");
      return box;
    }
  }
  if (j.contains("scene") && j.at("scene").is_object()) {
    for (const char* key : {"bounds", "scene_bounds"}) {
      if (j.at("scene").contains(key)) {
        auto box = BoundsFromJson(j.at("scene").at(key));
        if (box) return box;
      }
    }
  }
  return std::nullopt;
}

// The positions of points3D.txt (none when there is no file).
std::vector<Eigen::Vector3d> ReadSparsePoints(const std::string& path) {
  std::vector<Eigen::Vector3d> points;
  if (!FileExists(path)) return points;
  for (const ColmapPoint3D& p : ReadColmapPoints3D(path)) points.push_back(p.position);
  return points;
}

}  // namespace

MvsDataset ReadMvsDataset(const std::string& render_dir, int max_image_size_px) {
  OFFSITE_REQUIRE(fs::is_directory(render_dir), "{}: not a directory", render_dir);
  MvsDataset d;
  d.dir = render_dir;
  const std::string sparse = render_dir + "/sparse";
  OFFSITE_REQUIRE(fs::is_directory(sparse),
                  "{}: no sparse/ folder (expected the COLMAP text model cameras.txt, "
                  "images.txt, points3D.txt)",
                  render_dir);
  const ColmapModel model = ReadColmapTextModel(sparse);
  d.native_camera = model.camera;
  d.camera = ScaledCamera(model.camera, max_image_size_px);
  if (model.images.size() < 2)
    ThrowFileError(sparse + "/images.txt",
                   fmt::format("{} view(s): multi-view stereo needs at least two",
                               model.images.size()));
  std::set<std::string> names;
  std::set<int> ids;
  for (size_t i = 0; i < model.images.size(); ++i) {
    const ColmapImage& im = model.images[i];
    if (!names.insert(im.name).second)
      ThrowFileError(sparse + "/images.txt", "image name " + im.name + " appears twice");
    if (!ids.insert(im.image_id).second)
      ThrowFileError(sparse + "/images.txt", fmt::format("image id {} appears twice", im.image_id));
    if (!im.cam_from_world_translation.allFinite() || !im.cam_from_world_rotation.coeffs().allFinite())
      ThrowFileError(sparse + "/images.txt", "image " + im.name + " has a non-finite pose");
    MvsView v;
    v.index = static_cast<int>(i);
    v.image_id = im.image_id;
    v.name = im.name;
    v.stem = fs::path(im.name).stem().string();
    v.path = render_dir + "/images/" + im.name;
    v.cam_from_world = im.CamFromWorld();
    int w = 0, h = 0;
    if (!FileExists(v.path))
      ThrowFileError(v.path, "missing image (listed in " + sparse + "/images.txt)");
    if (!ReadImageFileSize(v.path, &w, &h)) {
      const ImageRgb8 img = ReadImageRgb8(v.path);  // other formats: decode to learn the size
      w = img.width;
      h = img.height;
    }
    if (w != d.native_camera.width || h != d.native_camera.height)
      ThrowFileError(v.path, fmt::format("image is {}x{} but {}/cameras.txt says {}x{}", w, h,
                                         sparse, d.native_camera.width,
                                         d.native_camera.height));
    d.views.push_back(v);
  }
  std::set<std::string> stems;
  for (const auto& v : d.views)
    if (!stems.insert(v.stem).second)
      ThrowFileError(sparse + "/images.txt", "two images share the file stem " + v.stem);
  for (size_t i = 0; i < d.views.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if ((d.views[i].Center() - d.views[j].Center()).norm() < 1e-9 &&
          d.views[i].cam_from_world.linear().isApprox(d.views[j].cam_from_world.linear(), 1e-12))
        spdlog::warn("{}: images {} and {} have the same pose", sparse, d.views[j].name,
                     d.views[i].name);
  d.scene_bounds = ReadRenderBounds(render_dir + "/render.json");
  d.sparse_points = ReadSparsePoints(sparse + "/points3D.txt");
  return d;
}

ImageRgb8 LoadViewImage(const MvsDataset& dataset, const MvsView& view) {
  ImageRgb8 img = ReadImageRgb8(view.path);
  if (img.width != dataset.native_camera.width || img.height != dataset.native_camera.height)
    ThrowFileError(view.path, fmt::format("image is {}x{}, the camera {}x{}", img.width,
                                          img.height, dataset.native_camera.width,
                                          dataset.native_camera.height));
  if (!dataset.scaled()) return img;
  cv::Mat src(img.height, img.width, CV_8UC3, img.data.data());
  cv::Mat dst;
  cv::resize(src, dst, cv::Size(dataset.camera.width, dataset.camera.height), 0, 0,
             cv::INTER_AREA);
  ImageRgb8 out(dst.cols, dst.rows);
  for (int y = 0; y < dst.rows; ++y)
    std::memcpy(out.At(0, y), dst.ptr<uint8_t>(y), static_cast<size_t>(dst.cols) * 3);
  return out;
}

std::optional<ImageF32> LoadGroundTruthDepth(const MvsDataset& dataset, const MvsView& view) {
  const std::string base = dataset.dir + "/depth/" + view.stem;
  ImageF32 depth;
  if (FileExists(base + ".pfm")) {
    depth = ReadPfm(base + ".pfm");
  } else if (FileExists(base + ".bin")) {
    depth = ReadColmapArray(base + ".bin");
  } else {
    return std::nullopt;
  }
  if (depth.channels != 1 || depth.width != dataset.native_camera.width ||
      depth.height != dataset.native_camera.height)
    ThrowFileError(base, fmt::format("ground-truth depth is {}x{}x{}, expected {}x{}x1",
                                     depth.width, depth.height, depth.channels,
                                     dataset.native_camera.width, dataset.native_camera.height));
  return depth;
}

}  // namespace offsite
