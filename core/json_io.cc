#include "core/json_io.h"

#include <ctime>
#include <fstream>

#include "core/atomic_file.h"

namespace offsite {

Json ReadJsonFile(const std::string& path) {
  std::string text = ReadFileToString(path);
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) ThrowFileError(path, "empty file");
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    ThrowFileError(path, std::string("not valid JSON: ") + e.what());
  }
}

void WriteJsonFile(const std::string& path, const Json& j) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << j.dump(2) << "\n"; });
}

StrictJson::StrictJson(const Json& j, std::string context) : j_(j), context_(std::move(context)) {
  if (!j_.is_object()) throw Error(context_ + ": expected a JSON object");
}

const Json& StrictJson::Raw(const std::string& key) {
  if (!j_.contains(key)) throw Error(fmt::format("{}: missing key \"{}\"", context_, key));
  used_.insert(key);
  return j_.at(key);
}

StrictJson StrictJson::Child(const std::string& key) {
  return StrictJson(Raw(key), context_ + ": " + key);
}

void StrictJson::Finish() const {
  std::string unknown;
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (!used_.count(it.key()) && it.key() != "format_version" && it.key() != "offsite_revision" && it.key().rfind("//", 0) != 0) {
      unknown += (unknown.empty() ? "" : ", ") + ("\"" + it.key() + "\"");
    }
  }
  if (!unknown.empty()) throw Error(fmt::format("{}: unknown key(s) {}", context_, unknown));
}

void JsonField<std::optional<double>>::Read(StrictJson& r, const char* key,
                                            std::optional<double>* field) {
  const Json& v = r.Raw(key);
  if (v.is_null()) {
    field->reset();
  } else {
    OFFSITE_REQUIRE(v.is_number(), "{}: key \"{}\" must be a number or null", r.context(), key);
    *field = v.get<double>();
  }
}

Json Provenance(int format_version) {
  return Json{{"format_version", format_version}, {"offsite_revision", GitRevision()}};
}

std::string UtcTimestamp() {
  std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buf;
}

}  // namespace offsite
