// dc3dcd: the headless command line. Every step the studio does is a subcommand here, on the same
// engine code path; nothing needs a display.
#include "cli_support.h"
#include "command_modules.h"
#include "compute/compute_threads.h"
#include "common/log.h"

using namespace dc3dcd;

namespace {

// The commands that only read, write or score files start at once; the rest compute with OpenMP
// (features, k-means, the network) and want its idle threads asleep (compute/compute_threads.h).
bool computes(const std::string& command) {
  for (const char* quick : {"", "info", "convert", "eval", "apply-mapping", "render", "tile"})
    if (command == quick) return false;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string requested = cli::requestedSubcommand(argc, argv);
  if (computes(requested)) useSleepingOpenMpWaits(argv);
  CLI::App app{"dc3dcd — unsupervised multiclass change detection between two LiDAR epochs (DC3DCD)",
               "dc3dcd"};
  app.set_version_flag("--version", std::string("dc3dcd ") + DC3DCD_VERSION);
  app.require_subcommand(1);
  app.fallthrough();
  auto& g = cli::globals();
  app.add_flag("-q,--quiet", g.quiet, "No progress bars or informational messages");
  app.add_flag("-v,--verbose", g.verbose, "Debug messages");
  app.add_option("--threads", g.threads, "Worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  for (cli::Registrar r : {cli::registerInfo, cli::registerConvert, cli::registerSimulate, cli::registerFeatures,
                            cli::registerBaseline, cli::registerEval, cli::registerDistance, cli::registerRegister,
                            cli::registerApplyMapping, cli::registerDsm, cli::registerTile}) r(app);
  // The network commands and render: their module is loaded only when one of them runs.
  for (const cli::CommandModule& m : cli::commandModules()) {
    bool wanted = false;
    for (const cli::ModuleCommand& c : m.commands) wanted = wanted || requested == c.name;
    cli::registerModuleCommands(app, m, wanted);
  }

  app.parse_complete_callback([&] {
    if (g.quiet) setLogLevel(LogLevel::Warning);
    if (g.verbose) setLogLevel(LogLevel::Debug);
    setComputeThreads(g.threads);
  });
  cli::installInterruptHandler();
  std::vector<std::string> args = cli::joinRegisterMethods(argc, argv);  // --register METHOD -> --register=METHOD
  std::vector<char*> joined;
  for (std::string& a : args) joined.push_back(a.data());
  try {
    app.parse(int(joined.size()), joined.data());
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help / the usage error
    return code == 0 ? 0 : 2;
  }
  return cli::exitCode();
}
