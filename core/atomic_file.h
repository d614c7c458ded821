// Outputs are written to a temporary name and renamed when complete, so an
// interrupted run never leaves a file that looks finished.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace offsite {

// Holds a temporary path next to `final_path` ("name.partial.ext", keeping the
// extension so format-sniffing writers work). Commit() renames it into place;
// the destructor removes the temporary if Commit() was never called.
class AtomicFile {
 public:
  explicit AtomicFile(std::string final_path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& temp_path() const { return temp_path_; }
  const std::string& final_path() const { return final_path_; }
  void Commit();

 private:
  std::string final_path_;
  std::string temp_path_;
  bool committed_ = false;
};

// Writes through `write` into a temporary file, then renames it to `path`.
// Creates the parent directory. Throws offsite::Error naming the path on failure.
void WriteFileAtomically(const std::string& path,
                         const std::function<void(std::ostream&)>& write, bool binary = false);

// Creates a directory (and parents); throws naming the path on failure.
void MakeDirectories(const std::string& path);

// Reads a whole file; throws naming the path when it cannot be read.
std::string ReadFileToString(const std::string& path);

bool FileExists(const std::string& path);

}  // namespace offsite
