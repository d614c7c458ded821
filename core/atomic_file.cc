#include "core/atomic_file.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace offsite {
namespace fs = std::filesystem;

AtomicFile::AtomicFile(std::string final_path) : final_path_(std::move(final_path)) {
  fs::path p(final_path_);
  if (p.has_parent_path()) MakeDirectories(p.parent_path().string());
  std::string stem = p.stem().string();
  std::string ext = p.extension().string();
  temp_path_ = (p.parent_path() / (stem + ".partial" + std::to_string(::getpid()) + ext)).string();
  if (p.parent_path().empty()) temp_path_ = stem + ".partial" + std::to_string(::getpid()) + ext;
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_path_, ec);
  }
}

void AtomicFile::Commit() {
  std::error_code ec;
  if (!fs::exists(temp_path_, ec)) ThrowFileError(final_path_, "nothing was written");
  fs::rename(temp_path_, final_path_, ec);
  if (ec) ThrowFileError(final_path_, "cannot rename temporary file: " + ec.message());
  committed_ = true;
}

void WriteFileAtomically(const std::string& path,
                         const std::function<void(std::ostream&)>& write, bool binary) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), binary ? std::ios::binary : std::ios::out);
    if (!out) ThrowFileError(path, "cannot open for writing");
    write(out);
    out.flush();
    if (!out) ThrowFileError(path, "write failed (disk full?)");
  }
  file.Commit();
}

void MakeDirectories(const std::string& path) {
  if (path.empty()) return;
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) ThrowFileError(path, "cannot create directory: " + ec.message());
}

std::string ReadFileToString(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowFileError(path, fs::exists(path) ? "cannot be read" : "no such file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool FileExists(const std::string& path) {
  std::error_code ec;
  return fs::exists(path, ec);
}

}  // namespace offsite
