// `offsite planners`: the planners `offsite plan --planner` knows, with what each is and the
// options a named configuration sets; --json for programs (the harness reads it).
#include <cstdio>

#include "app/cli.h"
#include "app/command.h"
#include "core/json_io.h"
#include "planner/planner_registry.h"

namespace offsite {
namespace {

int Run(int argc, char** argv) {
  CLI::App app{"Lists the planners of `offsite plan --planner`: name, whether it takes a view "
               "budget (--views), what it does, and the planner options it sets over the scene's."};
  bool json = false;
  app.add_flag("--json", json, "print a JSON array [{name, takes_view_budget, summary, "
                               "options_preset}] instead of a table");
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  const Json table = PlannersToJson();
  if (json) {
    std::printf("%s\n", table.dump(2).c_str());
    return 0;
  }
  for (const Json& p : table) {
    std::printf("%-11s %-9s %s\n", p["name"].get<std::string>().c_str(),
                p["takes_view_budget"].get<bool>() ? "--views" : "",
                p["summary"].get<std::string>().c_str());
    if (!p["options_preset"].empty())
      std::printf("%-21s options: %s\n", "", p["options_preset"].dump().c_str());
  }
  return 0;
}

}  // namespace

OFFSITE_REGISTER_COMMAND(planners, "planners", "list the planners of `offsite plan`", Run);

}  // namespace offsite
