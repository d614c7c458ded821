#include "core/json_eigen.h"

#include <vector>

#include "core/error.h"

namespace offsite {

void JsonField<Eigen::Vector3d>::Read(StrictJson& r, const char* key, Eigen::Vector3d* field) {
  std::vector<double> v;
  r.Get(key, &v);
  OFFSITE_REQUIRE(v.size() == 3, "{}: {} needs 3 numbers", r.context(), key);
  *field = Eigen::Vector3d(v[0], v[1], v[2]);
}

void JsonField<std::optional<Eigen::Vector2d>>::Read(StrictJson& r, const char* key,
                                                     std::optional<Eigen::Vector2d>* field) {
  const Json& v = r.Raw(key);
  if (v.is_null()) {
    field->reset();
  } else {
    OFFSITE_REQUIRE(v.is_array() && v.size() == 2 && v[0].is_number() && v[1].is_number(),
                    "{}: \"{}\" must be [x, y] or null", r.context(), key);
    *field = Eigen::Vector2d(v[0].get<double>(), v[1].get<double>());
  }
}

}  // namespace offsite
