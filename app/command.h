// The `offsite` executable is a table of subcommands. Each lives in its own
// app/<name>_command.cc and registers itself with OFFSITE_REGISTER_COMMAND.
#pragma once

#include <string>
#include <vector>

namespace offsite {

struct Command {
  std::string name;     // "plan", "scene", ...
  std::string summary;  // one line for `offsite --help`
  // Receives argv[0] = "offsite <name>" and the arguments after the name. Returns the exit
  // code; throws offsite::Error for environment failures (main prints "error: ...").
  int (*run)(int argc, char** argv);
};

bool RegisterCommand(const Command& command);
const std::vector<Command>& Commands();

}  // namespace offsite

#define OFFSITE_REGISTER_COMMAND(ident, name, summary, fn) \
  static const bool offsite_command_##ident = ::offsite::RegisterCommand({name, summary, fn})
