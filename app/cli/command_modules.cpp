#include "command_modules.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "cli_support.h"
#include "common/error.h"

namespace dc3dcd::cli {

namespace fs = std::filesystem;

const std::vector<CommandModule>& commandModules() {
  static const std::vector<CommandModule> modules = {
      {"dc3dcd-network.so", "dc3dcd_register_network_commands",
       "this build has no network support (the DC3DCD commands need LibTorch)",
       {{"train", "DC3DCD: train the change-segmentation network by deep clustering (or, with --supervised, on "
                  "true classes)"},
        {"predict", "A cluster (DC3DCD) or a class (supervised model, random forest) per epoch-2 point from a trained "
                    "model (a pair or a directory of tiles)"},
        {"refine", "Fine-tune DC3DCD on the analyst's names (a session, or a mapping and its clusters): a class per "
                   "point, mixed clusters split"},
        {"run", "DC3DCD end to end: train, predict, and with --truth the metrics table (a pair or a directory of tiles)"},
        {"demo", "The main job on the embedded default data: simulate, k-means baseline, DC3DCD training and "
                 "prediction, metrics side by side, change map"}}},
      {"dc3dcd-render.so", "dc3dcd_register_render_command",
       "rendering is not built in this dc3dcd (configure with -DDC3DCD_BUILD_UI=ON: Qt 5.15 and VTK 9)",
       {{"render", "Offscreen snapshot (PNG) of a cloud, a cluster or a change map (needs X: xvfb-run)"}}},
  };
  return modules;
}

const char* moduleCommandDescription(const std::string& name) {
  for (const CommandModule& m : commandModules())
    for (const ModuleCommand& c : m.commands)
      if (name == c.name) return c.description;
  return "";
}

std::string requestedSubcommand(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    if (std::strcmp(a, "--threads") == 0) {
      ++i;  // its value
      continue;
    }
    if (a[0] != '-') return a;
  }
  return "";
}

std::string modulePath(const char* file) {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path dir = ec ? fs::current_path() : exe.parent_path();
  return (dir / ".." / "lib" / "dc3dcd" / file).lexically_normal().string();
}

namespace {

void addStandIns(CLI::App& app, const CommandModule& module, const std::string& failure) {
  for (const ModuleCommand& c : module.commands) {
    CLI::App* cmd = app.add_subcommand(c.name, c.description);
    // Whatever follows is the real command's: kept here unparsed, not handed up to `dc3dcd`.
    cmd->prefix_command();
    cmd->allow_extras();
    cmd->fallthrough(false);
    cmd->callback([name = std::string(c.name), failure] {
      exitCode() = runGuarded([&] { throw Error(name + ": " + failure); });
    });
  }
}

}  // namespace

void registerModuleCommands(CLI::App& app, const CommandModule& module, bool load) {
  if (!load) return addStandIns(app, module, "internal error: its module was not loaded");
  const std::string path = modulePath(module.file);
  // RTLD_NOW: a module that does not match this executable fails here, with the missing symbol.
  void* handle = ::access(path.c_str(), F_OK) == 0 ? dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL) : nullptr;
  if (!handle) {
    const char* why = ::access(path.c_str(), F_OK) == 0 ? dlerror() : "no such file";
    return addStandIns(app, module, std::string(module.missing) + ": " + path + ": " + why);
  }
  using Entry = void (*)(CLI::App*);
  auto entry = reinterpret_cast<Entry>(dlsym(handle, module.entry));
  if (!entry)
    return addStandIns(app, module, path + " has no entry point " + module.entry + " (a module of another dc3dcd?)");
  entry(&app);  // the module stays loaded until exit
}

}  // namespace dc3dcd::cli
