// Shared CLI11 conventions for subcommands.
#pragma once

#include <CLI/CLI.hpp>
#include <set>
#include <string>

namespace offsite {

// Parses argv with `app`; returns -1 to go on, or the exit code (0 for --help, 2 for a
// usage error, with CLI11's message on stderr).
inline int ParseCli(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "error: ");
    return app.exit(e) == 0 ? 0 : 2;
  }
  return -1;
}

// Which options a parsed command line gave, by long name ("--lat"), for the stages that
// take what was parsed as plain data.
class GivenOptions {
 public:
  GivenOptions() = default;
  explicit GivenOptions(const CLI::App& app) {
    for (const CLI::Option* o : app.get_options())
      if (o->count() > 0)
        for (const std::string& name : o->get_lnames()) names_.insert("--" + name);
  }
  bool operator()(const std::string& name) const { return names_.count(name) > 0; }

 private:
  std::set<std::string> names_;
};

}  // namespace offsite
