// offsite: simulation-in-the-loop evaluation of aerial path planners for urban 3D
// reconstruction. `offsite <command> --help` documents each command.
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>

#include "app/command.h"
#include "core/error.h"
#include "core/json_io.h"

namespace offsite {

static std::vector<Command>& Registry() {
  static std::vector<Command> commands;
  return commands;
}

bool RegisterCommand(const Command& command) {
  Registry().push_back(command);
  std::sort(Registry().begin(), Registry().end(),
            [](const Command& a, const Command& b) { return a.name < b.name; });
  return true;
}

const std::vector<Command>& Commands() { return Registry(); }

}  // namespace offsite

static void PrintUsage(FILE* out) {
  std::fprintf(out,
               "offsite %s: aerial path planning for urban reconstruction, and its harness\n\n"
               "usage: offsite <command> [options]   (offsite <command> --help for details)\n\n"
               "commands:\n",
               offsite::GitRevision());
  for (const auto& c : offsite::Commands())
    std::fprintf(out, "  %-12s %s\n", c.name.c_str(), c.summary.c_str());
}

int main(int argc, char** argv) {
  auto logger = spdlog::stderr_color_mt("offsite");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  if (const char* level = std::getenv("OFFSITE_LOG")) spdlog::set_level(spdlog::level::from_str(level));
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    PrintUsage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  if (!std::strcmp(argv[1], "--version")) {
    std::printf("offsite %s\n", offsite::GitRevision());
    return 0;
  }
  for (const auto& c : offsite::Commands()) {
    if (c.name != argv[1]) continue;
    std::string prog = std::string("offsite ") + argv[1];
    std::vector<char*> args;
    args.push_back(prog.data());
    for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
    try {
      return c.run(static_cast<int>(args.size()), args.data());
    } catch (const offsite::Error& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 1;
    } catch (const std::bad_alloc&) {
      std::fprintf(stderr, "error: out of memory\n");
      return 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: internal: %s\n", e.what());
      return 1;
    }
  }
  std::fprintf(stderr, "error: unknown command '%s'\n\n", argv[1]);
  PrintUsage(stderr);
  return 2;
}
