// Subcommand registry of the m4face program. Each cmd_*.cpp registers one subcommand:
//
//   static m4face::cli::RunFn add_info(CLI::App& sub) { ...add options...; return [=] { ... }; }
//   M4FACE_COMMAND(info, 10, "Print a FAP stream's header, frames, masks and ranges", add_info)
//
// The run function returns the exit code: 0 success, 1 bad input or failed check,
// 2 usage error. Errors go to stderr as "m4face <cmd>: <file:line:col>: message".
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace m4face::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

using RunFn = std::function<int()>;
using AddFn = RunFn (*)(CLI::App& sub);

struct CommandDef {
  const char* name;
  int order;  // position in --help
  const char* description;
  AddFn add;
};

bool register_command(const CommandDef& def);

// Prints "m4face <command>: <message>" to stderr and returns kExitFailure.
int fail(const std::string& command, const std::string& message);

}  // namespace m4face::cli

#define M4FACE_COMMAND(name, order, description, add_fn)                \
  [[maybe_unused]] static const bool m4face_command_registered_##name = \
      ::m4face::cli::register_command({#name, order, description, add_fn});
