// What every bench shares: its command line (CLI11, with --json FILE) and the JSON document
// that --json writes, which scripts/bench-report turns into docs/benchmarks.md:
//
//   {"format_version": 1, "bench": "mvs",
//    "command": "build/bench/bench_mvs --synthetic DIR ...",
//    "machine": {"cores": 2, "cpu": "AMD EPYC"},
//    "tables": [{"title": "...", "columns": [...], "rows": [[...], ...], "notes": "..."}]}
//
// A bench keeps printing its human-readable figures on stdout and adds the same figures,
// rounded as printed, to tables here.
#pragma once

#include <CLI/CLI.hpp>
#include <deque>
#include <string>
#include <vector>

#include "core/json_io.h"

namespace offsite {

// One table of figures: a row holds one value (number or string) per column.
struct BenchTable {
  std::string title;
  std::vector<std::string> columns;
  Json rows = Json::array();
  std::string notes;  // what the figures are (medians of how many runs), what was skipped

  // Appends a row; throws when it does not have one value per column.
  void AddRow(Json row);
};

class BenchJson {
 public:
  // `bench` is the short name (mvs, planner, ...); argv as main received it.
  BenchJson(std::string bench, int argc, char** argv);

  // A new table, kept in the order added (the reference stays valid).
  BenchTable& AddTable(std::string title, std::vector<std::string> columns, std::string notes = "");

  Json ToJson() const;
  // Writes ToJson() to `path` atomically; nothing when `path` is empty.
  void Write(const std::string& path) const;

  const std::string& command() const { return command_; }

 private:
  std::string bench_;
  std::string command_;
  std::deque<BenchTable> tables_;
};

// The command line as run, the binary named build/bench/bench_<bench>, every argument
// quoted for a POSIX shell where it needs it.
std::string BenchCommandLine(const std::string& bench, int argc, char** argv);

// {"cores": hardware threads, "cpu": the first "model name" of /proc/cpuinfo}.
Json MachineJson();

// `value` rounded to `digits` decimals, as a bench prints it (%.Nf): an integer for 0
// digits; NaN and infinities become null.
Json Rounded(double value, int digits);

// Adds --json FILE to a bench's options (parse them with app/cli.h's ParseCli).
void AddJsonOption(CLI::App& app, std::string* path);

}  // namespace offsite
