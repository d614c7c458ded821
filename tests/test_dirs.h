// Scratch paths for tests, inside this build's folder (<build>/tests_tmp/), not in /tmp:
// two checkouts (a CI clone and a working tree, or two worktrees) running their tests at
// the same time never share one, and `rm -rf build` takes them all away.
#pragma once

#include <filesystem>
#include <string>

namespace offsite {
namespace testing_dirs {

// <build>/tests_tmp/<name>, removed if it exists (its parent folder exists).
inline std::string TestPath(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(OFFSITE_BINARY_DIR) / "tests_tmp" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p.parent_path());
  return p.string();
}

// A file of the real data sets kept in the repository (data/<rel>, see data/README.md).
// They are part of every checkout: a test that needs one fails when it is missing.
inline std::string DataPath(const std::string& rel) {
  return (std::filesystem::path(OFFSITE_SOURCE_DIR) / "data" / rel).string();
}

// The same path, created empty.
inline std::string FreshTestDir(const std::string& name) {
  const std::string d = TestPath(name);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace testing_dirs
}  // namespace offsite
