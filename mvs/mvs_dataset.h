// A render folder as the MVS reads it: the COLMAP text model (known poses, one PINHOLE
// camera), the images, the scene bounds when render.json gives them, and the working
// resolution. Everything is validated before any output is written.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"

namespace offsite {

struct MvsView {
  int index = 0;         // 0-based position in the dataset (images.txt order)
  int image_id = 0;      // COLMAP image id
  std::string name;      // file name relative to images/ (as in images.txt)
  std::string stem;      // name without folders and extension ("00012")
  std::string path;      // images/<name>
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  Eigen::Vector3d Center() const { return cam_from_world.inverse().translation(); }
  Eigen::Matrix3d WorldFromCamRotation() const { return cam_from_world.linear().transpose(); }
};

struct MvsDataset {
  std::string dir;                  // the render folder
  PinholeCamera native_camera;      // as in sparse/cameras.txt
  PinholeCamera camera;             // at the working resolution (after max_image_size_px)
  std::vector<MvsView> views;
  // Axis-aligned scene bounds in the model's world frame, when render.json gives them.
  std::optional<Eigen::AlignedBox3d> scene_bounds;
  // Sparse points of points3D.txt (usually empty for a render).
  std::vector<Eigen::Vector3d> sparse_points;
  bool scaled() const {
    return camera.width != native_camera.width || camera.height != native_camera.height;
  }
};

// Reads and checks `render_dir`: sparse/ (one camera, >= 2 images), every image present
// with the camera's size (read from the file header), distinct names. Throws offsite::Error
// naming the file and the problem.
MvsDataset ReadMvsDataset(const std::string& render_dir, int max_image_size_px);

// The camera scaled so that its longer side is at most max_size_px (0 = unchanged).
PinholeCamera ScaledCamera(const PinholeCamera& camera, int max_size_px);
// The camera of an image of width x height pixels covering the same view (intrinsics scaled
// per axis).
PinholeCamera CameraAtSize(const PinholeCamera& camera, int width, int height);

// Width and height from a PNG or JPEG header without decoding; false if not recognised.
bool ReadImageFileSize(const std::string& path, int* width, int* height);

// The image of `view` at the dataset's working resolution (area-resampled when scaled).
// Throws naming the file if it cannot be read or its size differs from the camera.
ImageRgb8 LoadViewImage(const MvsDataset& dataset, const MvsView& view);

// Ground-truth depth of a view (render's depth/<stem>.pfm or .bin) at native resolution,
// if present: for measuring only, never used by the reconstruction.
std::optional<ImageF32> LoadGroundTruthDepth(const MvsDataset& dataset, const MvsView& view);

}  // namespace offsite
