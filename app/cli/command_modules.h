// Subcommands whose code lives in a shared module that `dc3dcd` loads only when one of them runs:
// the network commands (LibTorch, dc3dcd-network.so) and render (VTK, dc3dcd-render.so). Loading
// and relocating LibTorch takes ~0.7 s, longer than `info` or `convert` on a small file take in
// all; the executable links neither library. A module finds the engine in the executable (it
// exports the Torch-free areas whole), so there is one copy of the global state (log level,
// thread policy, interrupt flag, exit code). Modules are looked up in <exe>/../lib/dc3dcd/: the
// same relative place in the build tree (build/app/dc3dcd, build/lib/dc3dcd/) and in an install.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace dc3dcd::cli {

struct ModuleCommand {
  const char* name;
  const char* description;
};

struct CommandModule {
  const char* file;     // e.g. "dc3dcd-network.so"
  const char* entry;    // extern "C" void entry(CLI::App*): registers the module's commands
  const char* missing;  // why the commands are unavailable when the file is absent
  std::vector<ModuleCommand> commands;
};

const std::vector<CommandModule>& commandModules();

// The subcommand named on the command line (the first word that is neither an option nor the
// value of --threads), or "" when none is.
std::string requestedSubcommand(int argc, char** argv);

// <exe>/../lib/dc3dcd/<file>.
std::string modulePath(const char* file);

// Registers the module's commands in `app`: the real ones (the module loaded) when `load`, else
// stand-ins that only carry the name and description for --help. A module that cannot be loaded
// leaves stand-ins that fail with one line naming the module and the loader's reason.
void registerModuleCommands(CLI::App& app, const CommandModule& module, bool load);

}  // namespace dc3dcd::cli
