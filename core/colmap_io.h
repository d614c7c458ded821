// COLMAP's text model (cameras.txt, images.txt, points3D.txt) for known poses.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"

namespace offsite {

struct ColmapImage {
  int image_id = 0;   // 1-based, as COLMAP expects
  int camera_id = 1;
  std::string name;   // file name relative to the images folder
  Eigen::Quaterniond cam_from_world_rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d cam_from_world_translation = Eigen::Vector3d::Zero();
  Eigen::Isometry3d CamFromWorld() const;
  static ColmapImage FromWorldFromCam(int image_id, const std::string& name,
                                      const Eigen::Isometry3d& world_from_cam, int camera_id = 1);
};

struct ColmapModel {
  PinholeCamera camera;  // one PINHOLE camera, id 1
  std::vector<ColmapImage> images;
};

// Writes cameras.txt, images.txt (QW QX QY QZ TX TY TZ, an empty points line per image) and
// an empty points3D.txt into `dir` (created), each atomically.
void WriteColmapTextModel(const std::string& dir, const ColmapModel& model);
// Reads the same; PINHOLE, SIMPLE_PINHOLE cameras only (one camera). Throws naming the file.
ColmapModel ReadColmapTextModel(const std::string& dir);

// One row of points3D.txt: POINT3D_ID X Y Z R G B ERROR TRACK[] as (IMAGE_ID, POINT2D_IDX).
struct ColmapPoint3D {
  int64_t id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3i rgb = Eigen::Vector3i::Zero();  // 0..255
  double error_px = 0;                             // mean reprojection error
  std::vector<std::pair<int, int>> track;          // (image id, index of the 2D point)
};

// Reads points3D.txt (comment lines start with '#'). Throws naming the file on a row that
// lacks a field, has a non-finite position or an unpaired track entry.
std::vector<ColmapPoint3D> ReadColmapPoints3D(const std::string& path);

}  // namespace offsite
