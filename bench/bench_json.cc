#include "bench/bench_json.h"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <thread>
#include <utility>

#include "core/error.h"

namespace offsite {

void BenchTable::AddRow(Json row) {
  OFFSITE_CHECK(row.is_array() && row.size() == columns.size(),
                "bench table \"{}\": a row of {} values for {} columns", title, row.size(),
                columns.size());
  rows.push_back(std::move(row));
}

BenchJson::BenchJson(std::string bench, int argc, char** argv)
    : bench_(std::move(bench)), command_(BenchCommandLine(bench_, argc, argv)) {}

BenchTable& BenchJson::AddTable(std::string title, std::vector<std::string> columns,
                                std::string notes) {
  BenchTable& t = tables_.emplace_back();
  t.title = std::move(title);
  t.columns = std::move(columns);
  t.notes = std::move(notes);
  return t;
}

Json BenchJson::ToJson() const {
  Json tables = Json::array();
  for (const BenchTable& t : tables_)
    tables.push_back(
        {{"title", t.title}, {"columns", t.columns}, {"rows", t.rows}, {"notes", t.notes}});
  return {{"format_version", 1},
          {"bench", bench_},
          {"command", command_},
          {"machine", MachineJson()},
          {"tables", tables}};
}

void BenchJson::Write(const std::string& path) const {
  if (!path.empty()) WriteJsonFile(path, ToJson());
}

namespace {

// `arg` as a POSIX shell reads it back: bare when it holds only safe characters, else in
// single quotes.
std::string ShellQuote(const std::string& arg) {
  const bool safe = !arg.empty() && arg.find_first_not_of(
                                        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                        "0123456789_-+=.,:/@%") == std::string::npos;
  if (safe) return arg;
  std::string q = "'";
  for (char c : arg) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

std::string BenchCommandLine(const std::string& bench, int argc, char** argv) {
  std::string line = "build/bench/bench_" + bench;
  for (int i = 1; i < argc; ++i) line += " " + ShellQuote(argv[i]);
  return line;
}

Json MachineJson() {
  std::string cpu = "unknown";
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) != 0) continue;
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    const size_t begin = line.find_first_not_of(" \t", colon + 1);
    if (begin != std::string::npos) cpu = line.substr(begin);
    break;
  }
  return {{"cores", static_cast<int>(std::thread::hardware_concurrency())}, {"cpu", cpu}};
}

Json Rounded(double value, int digits) {
  if (!std::isfinite(value)) return nullptr;
  if (digits <= 0) return static_cast<int64_t>(std::llround(value));
  const double scale = std::pow(10.0, digits);
  return std::round(value * scale) / scale;
}

void AddJsonOption(CLI::App& app, std::string* path) {
  app.add_option("--json", *path,
                 "also write the figures as one JSON document to FILE (for scripts/bench-report)")
      ->type_name("FILE");
}

}  // namespace offsite
