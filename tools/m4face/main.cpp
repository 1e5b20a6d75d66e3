// The m4face program: a thin shell over the library modules; each subcommand registers
// itself from its own cmd_*.cpp (see command.h).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <vector>

#include "cli_output.h"
#include "command.h"

namespace m4face::cli {
namespace {
std::vector<CommandDef>& registry() {
  static std::vector<CommandDef> defs;
  return defs;
}
}  // namespace

bool register_command(const CommandDef& def) {
  registry().push_back(def);
  return true;
}

int fail(const std::string& command, const std::string& message) {
  std::cerr << "m4face " << command << ": " << message << "\n";
  return kExitFailure;
}

}  // namespace m4face::cli

int main(int argc, char** argv) {
  using namespace m4face::cli;
  CLI::App app{"m4face: MPEG-4 facial animation codec and player", "m4face"};
  app.set_version_flag("--version", std::string("m4face ") + M4FACE_VERSION);
  app.require_subcommand(1);
  app.fallthrough(false);

  auto defs = registry();
  std::sort(defs.begin(), defs.end(),
            [](const CommandDef& a, const CommandDef& b) { return a.order < b.order; });
  std::vector<std::pair<CLI::App*, RunFn>> commands;
  for (const CommandDef& def : defs) {
    CLI::App* sub = app.add_subcommand(def.name, def.description);
    commands.emplace_back(sub, def.add(*sub));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    // --help and --version are successes; anything else is a usage error.
    return code == 0 ? kExitOk : kExitUsage;
  }
  for (auto& [sub, run] : commands) {
    if (sub->parsed()) {
      int code = kExitFailure;
      try {
        code = run();
      } catch (const std::exception& e) {
        code = fail(sub->get_name(), std::string("internal error: ") + e.what());
      }
      // A report that did not reach stdout (a full disk, /dev/full) is a failure. A command
      // that failed has said why already (for a stream to stdout, that very write error), so
      // only a success is checked here: the error is told once.
      if (m4face::Status st = flush_stdout(); !st.ok() && code == kExitOk) {
        fail(sub->get_name(), st.error().to_string());
        code = kExitFailure;
      }
      return code;
    }
  }
  return kExitUsage;
}
