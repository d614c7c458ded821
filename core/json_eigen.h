// Eigen vectors as members of options structs read and written by Fields() (core/json_io.h).
#pragma once

#include <Eigen/Core>

#include <optional>

#include "core/json_io.h"

namespace offsite {

// [x, y, z]; anything but three numbers is an error.
template <>
struct JsonField<Eigen::Vector3d> {
  static void Read(StrictJson& r, const char* key, Eigen::Vector3d* field);
  static Json Write(const Eigen::Vector3d& field) { return {field.x(), field.y(), field.z()}; }
};

// [x, y], or null for unset.
template <>
struct JsonField<std::optional<Eigen::Vector2d>> {
  static void Read(StrictJson& r, const char* key, std::optional<Eigen::Vector2d>* field);
  static Json Write(const std::optional<Eigen::Vector2d>& field) {
    return field ? Json::array({field->x(), field->y()}) : Json(nullptr);
  }
};

}  // namespace offsite
