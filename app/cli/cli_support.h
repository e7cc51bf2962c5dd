// What every subcommand of the `dc3dcd` command line shares: the progress bar on stderr (only when
// stderr is a terminal, silenced by --quiet), Ctrl+C → cancellation (exit 130, outputs never
// half-written), and the mapping of errors to exit codes (0 ok, 1 bad input or failed computation,
// 2 usage, 130 cancelled).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "common/progress.h"
#include "sim/city_simulator.h"
#include "workflow/epoch_files.h"

namespace dc3dcd::cli {

struct GlobalOptions {
  bool quiet = false;
  bool verbose = false;
  int threads = 0;  // 0: all cores
};
GlobalOptions& globals();

// Draws "[#####.....]  45%  message" on stderr, throttled; cancel when Ctrl+C was pressed.
class ProgressBar final : public Progress {
 public:
  explicit ProgressBar(std::string task);
  ~ProgressBar() override;
  void report(double fraction, const std::string& message) override;
  bool cancelRequested() const override;

 private:
  std::string task_;
  bool draw_;
  std::mutex mutex_;
  double lastDrawn_ = -1;
  long long lastTimeMs_ = 0;
};

// Installs the SIGINT handler that turns Ctrl+C into cancellation.
void installInterruptHandler();

// Runs a subcommand body and maps exceptions to exit codes with one line on stderr.
int runGuarded(const std::function<void()>& body);

// Registration of the subcommands (one file each); each sets the subcommand's callback.
using Registrar = void (*)(CLI::App& app);
void registerInfo(CLI::App& app);
void registerConvert(CLI::App& app);
void registerSimulate(CLI::App& app);
void registerFeatures(CLI::App& app);
void registerBaseline(CLI::App& app);
void registerEval(CLI::App& app);
void registerDistance(CLI::App& app);
void registerRegister(CLI::App& app);
void registerApplyMapping(CLI::App& app);
void registerDsm(CLI::App& app);
void registerTile(CLI::App& app);
// train, predict, run, demo and render are registered by their modules (command_modules.h).
// The one-line description of a module's subcommand (the same text with or without the module).
const char* moduleCommandDescription(const std::string& name);
// --register [METHOD] (--register-method METHOD: the older spelling, still accepted),
// --offset-warning, --remove-outliers, --outlier-mean-k, --outlier-std-mul: the preparation of the
// pair that every command reading a pair shares (workflow/epoch_files.h).
// `registerCommand`: the options of `register` itself (--method, always registering).
struct PairPreparationOptions {
  std::string method;       // --register's word ("true" for a bare --register), or register's --method
  std::string aliasMethod;  // --register-method
  bool registerCommand = false;
  dc3dcd::PairPreparation preparation;
};
void addPairPreparationOptions(CLI::App* cmd, PairPreparationOptions& o, bool registerCommand = false);
// The preparation with the method word resolved through the one validator
// (registration/epoch_registration.h): UsageError for an unknown word, for icp / gicp without
// PCL, and for two different methods (--register A --register-method B).
const dc3dcd::PairPreparation& resolvePairPreparation(PairPreparationOptions& o);
// The command line with every `--register METHOD` joined into `--register=METHOD`, METHOD being
// the next word when isRegisterMethodWord: --register is a flag, so that `--register E1 E2`
// keeps E1 as an epoch and registers with the default method.
std::vector<std::string> joinRegisterMethods(int argc, char** argv);
// Options of the city simulator, shared by simulate and demo: --seed, --vary and one option per
// dc3dcd::citySimParameters().
struct SimulationOptions {
  dc3dcd::CitySimOptions sim;  // as given (defaults elsewhere)
  std::uint64_t varySeed = 0;
  CLI::Option *vary = nullptr, *edgeChanges = nullptr;
  std::vector<std::pair<CLI::Option*, double dc3dcd::CitySimOptions::*>> fields;
  // What to simulate: with --vary, the drawn parameters and those given explicitly.
  dc3dcd::CitySimOptions resolve() const;
};
void addSimulationOptions(CLI::App* cmd, SimulationOptions& options);

// The exit code a subcommand callback leaves for main().
int& exitCode();

}  // namespace dc3dcd::cli
