#include "tests/fuzz/fuzz_input.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <system_error>
#include <filesystem>
#include <fstream>

namespace offsite::fuzz {

namespace {
// This process's input folder, removed when the process ends.
struct InputFolder {
  std::string dir;
  InputFolder() {
    namespace fs = std::filesystem;
    const fs::path base = fs::is_directory("/dev/shm") ? "/dev/shm" : fs::temp_directory_path();
    dir = (base / ("offsite-fuzz-" + std::to_string(getpid()))).string();
    fs::create_directories(dir);
  }
  ~InputFolder() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

const std::string& InputDir() {
  static const InputFolder folder;
  return folder.dir;
}
}  // namespace

std::string WriteInput(std::string_view bytes, const std::string& name) {
  const std::string path = InputDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) AbortOnFinding("fuzz", "harness", ("cannot write " + path).c_str());
  return path;
}

std::vector<std::string_view> SplitInput(const uint8_t* data, size_t size, int parts) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> out;
  const std::string_view mark = "\n#@@\n";
  while (static_cast<int>(out.size()) + 1 < parts) {
    const size_t at = rest.find(mark);
    if (at == std::string_view::npos) break;
    out.push_back(rest.substr(0, at + 1));
    rest.remove_prefix(at + mark.size());
  }
  out.push_back(rest);
  while (static_cast<int>(out.size()) < parts) out.emplace_back();
  return out;
}

void AbortOnFinding(const char* target, const char* what, const char* message) {
  std::fprintf(stderr, "fuzz %s: finding: %s escaped the parser: %s\n", target, what, message);
  std::fflush(stderr);
  std::abort();
}

}  // namespace offsite::fuzz
