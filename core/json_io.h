// JSON files and strict option parsing: an unknown key is an error, not a silent default.
#pragma once

#include <nlohmann/json.hpp>

#include <set>
#include <string>

#include "core/error.h"

namespace offsite {

using Json = nlohmann::json;

// Reads and parses a JSON file; throws naming the file and the parse position.
Json ReadJsonFile(const std::string& path);

// Writes `j` (pretty, 2-space indent, trailing newline) atomically.
void WriteJsonFile(const std::string& path, const Json& j);

// Reads an object's keys into typed fields and complains about the rest.
//
//   StrictJson r(j, "scene.json: camera");
//   r.Get("focal_mm", &opts.focal_mm);     // optional: keeps the default
//   r.Require("width_px", &opts.width_px); // mandatory
//   r.Finish();                            // throws on keys nobody read
class StrictJson {
 public:
  StrictJson(const Json& j, std::string context);

  bool Has(const std::string& key) const { return j_.contains(key); }
  const Json& Raw(const std::string& key);  // marks the key used; throws if absent

  template <typename T>
  bool Get(const std::string& key, T* out) {
    if (!j_.contains(key)) return false;
    used_.insert(key);
    try {
      *out = j_.at(key).get<T>();
    } catch (const nlohmann::json::exception& e) {
      throw Error(fmt::format("{}: key \"{}\" has the wrong type: {}", context_, key, e.what()));
    }
    return true;
  }

  template <typename T>
  void Require(const std::string& key, T* out) {
    if (!Get(key, out)) throw Error(fmt::format("{}: missing key \"{}\"", context_, key));
  }

  // A nested object with its own strict reading.
  StrictJson Child(const std::string& key);

  void Finish() const;  // throws listing every unknown key
  const std::string& context() const { return context_; }

 private:
  const Json& j_;
  std::string context_;
  std::set<std::string> used_;
};

// Fields every output JSON carries: format_version and the offsite revision. No time
// stamp, so that the same inputs give byte-identical files; add UtcTimestamp() to
// summaries where a date is wanted.
Json Provenance(int format_version);
std::string UtcTimestamp();

// The git revision this binary was built from ("unknown" outside a checkout).
const char* GitRevision();

}  // namespace offsite
