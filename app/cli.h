// Shared CLI11 conventions for subcommands.
#pragma once

#include <CLI/CLI.hpp>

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

}  // namespace offsite
