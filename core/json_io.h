// JSON files and strict option parsing: an unknown key is an error, not a silent default.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <utility>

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

  // An integral field takes only a whole JSON number inside its type's range: 2.5 for a
  // count or -1 for a seed is an error, never truncated or wrapped.
  template <typename T>
  bool Get(const std::string& key, T* out) {
    if (!j_.contains(key)) return false;
    used_.insert(key);
    const Json& v = j_.at(key);
    if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) CheckInteger<T>(key, v);
    try {
      *out = v.get<T>();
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
  template <typename T>
  void CheckInteger(const std::string& key, const Json& v) const {
    const auto fail = [&](const char* why) {
      throw Error(fmt::format("{}: key \"{}\" is {}: {}", context_, key, v.dump(), why));
    };
    if (!v.is_number_integer()) fail("not a whole number");
    if (v.is_number_unsigned()) {
      if (v.get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<T>::max())) fail("too large");
    } else {
      const int64_t x = v.get<int64_t>();
      if (std::is_unsigned_v<T> && x < 0) fail("must not be negative");
      if (std::is_signed_v<T> && (x < static_cast<int64_t>(std::numeric_limits<T>::min()) ||
                                  x > static_cast<int64_t>(std::numeric_limits<T>::max())))
        fail("out of range");
    }
  }

  const Json& j_;
  std::string context_;
  std::set<std::string> used_;
};

// Options structs name each of their JSON fields once, in a static member template
//
//   template <class S, class V> static void Fields(S& s, V&& v) {
//     v("forward_overlap", s.forward_overlap);   // key, member (S is T or const T)
//     v("tsp", s.tsp);                           // a nested options struct
//   }
//
// and read and write themselves with ReadFields / WriteFields. A member that is itself an
// options struct (a static FromJson(json, context, defaults) and a ToJson()) goes through
// those, so its own checks and messages apply, with the context "context: key".
//
// A member of another type (an optional, an Eigen vector) names how it is read and written
// with a JsonField specialisation, beside the type:
//
//   template <> struct JsonField<T> {
//     static void Read(StrictJson& r, const char* key, T* field);  // when r.Has(key)
//     static Json Write(const T& field);
//   };
template <class T>
struct JsonField {};

// std::optional<double>: a number, or null for unset.
template <>
struct JsonField<std::optional<double>> {
  static void Read(StrictJson& r, const char* key, std::optional<double>* field);
  static Json Write(const std::optional<double>& field) {
    return field ? Json(*field) : Json(nullptr);
  }
};

namespace json_fields_detail {
template <class T, class = void>
struct IsOptions : std::false_type {};
template <class T>
struct IsOptions<T, std::void_t<decltype(T::FromJson(std::declval<const Json&>(), std::string(),
                                                     std::declval<const T&>())),
                                decltype(std::declval<const T&>().ToJson())>> : std::true_type {};
template <class T, class = void>
struct HasJsonField : std::false_type {};
template <class T>
struct HasJsonField<T, std::void_t<decltype(JsonField<T>::Write(std::declval<const T&>()))>>
    : std::true_type {};
}  // namespace json_fields_detail

// `defaults` with every key of `j` that T::Fields names read over it; any other key is an
// error naming `context`. The caller checks the values.
template <class T>
T ReadFields(const Json& j, const std::string& context, const T& defaults) {
  T o = defaults;
  StrictJson r(j, context);
  T::Fields(o, [&](const char* key, auto& field) {
    using F = std::decay_t<decltype(field)>;
    if constexpr (json_fields_detail::HasJsonField<F>::value) {
      if (r.Has(key)) JsonField<F>::Read(r, key, &field);
    } else if constexpr (json_fields_detail::IsOptions<F>::value) {
      if (r.Has(key)) field = F::FromJson(r.Raw(key), context + ": " + key, field);
    } else {
      r.Get(key, &field);
    }
  });
  r.Finish();
  return o;
}

// Every field T::Fields names, as a JSON object.
template <class T>
Json WriteFields(const T& o) {
  Json j = Json::object();
  T::Fields(o, [&](const char* key, const auto& field) {
    using F = std::decay_t<decltype(field)>;
    if constexpr (json_fields_detail::HasJsonField<F>::value) {
      j[key] = JsonField<F>::Write(field);
    } else if constexpr (json_fields_detail::IsOptions<F>::value) {
      j[key] = field.ToJson();
    } else {
      j[key] = field;
    }
  });
  return j;
}

// Which key of an options struct makes its Check() fail, for messages that name the key
// instead of printing the whole options object.
// The keys of `o` (as T::Fields names them) that alone make o.Check() fail: those that, set
// back to T's default, let Check() hold; each as `"key": value`, comma-separated. "" when
// no single key does (then the values fail together).
template <class T>
std::string FailingKeys(const T& o) {
  const T defaults{};
  const Json values = WriteFields(o);
  int count = 0;
  T::Fields(defaults, [&](const char*, const auto&) { ++count; });
  std::string keys;
  for (int k = 0; k < count; ++k) {
    T c = o;
    const char* name = nullptr;
    int i = 0;
    T::Fields(c, [&](const char* key, auto& field) {
      if (i++ != k) return;
      name = key;
      int j = 0;
      T::Fields(defaults, [&](const char*, const auto& d) {
        if constexpr (std::is_same_v<std::decay_t<decltype(d)>, std::decay_t<decltype(field)>>)
          if (j == k) field = d;
        ++j;
      });
    });
    if (c.Check())
      keys += (keys.empty() ? "" : ", ") + ("\"" + std::string(name) + "\": " + values[name].dump());
  }
  return keys;
}

// 'invalid "key": value (<requirement>)' for a failed Check(), naming each key that alone
// fails, else "invalid values together (<requirement>)".
template <class T>
std::string OptionsProblem(const T& o, const std::string& requirement) {
  const std::string keys = FailingKeys(o);
  return (keys.empty() ? std::string("invalid values together") : "invalid " + keys) + " (" +
         requirement + ")";
}

// ReadFields, then T::Check(); a failed check throws "<context>: <problem>", the problem
// naming the failing keys (OptionsProblem), e.g. 'invalid "overlap_ratio": 1.5 (needs
// 0 <= overlap_ratio < 1 and oversampling >= 1)'.
template <class T>
T ReadCheckedFields(const Json& j, const std::string& context, const T& defaults,
                    const char* requirement) {
  T o = ReadFields(j, context, defaults);
  if (!o.Check()) throw Error(context + ": " + OptionsProblem(o, requirement));
  return o;
}

// Fields every output JSON carries: format_version and the offsite revision. No time
// stamp, so that the same inputs give byte-identical files; add UtcTimestamp() to
// summaries where a date is wanted.
Json Provenance(int format_version);
std::string UtcTimestamp();

// The git revision this binary was built from ("unknown" outside a checkout).
const char* GitRevision();

}  // namespace offsite
