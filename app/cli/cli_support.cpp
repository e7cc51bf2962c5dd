#include "cli_support.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>

#include "common/error.h"
#include "common/process_group.h"

namespace dc3dcd::cli {

namespace {
std::atomic<bool> g_interrupted{false};
void onInterrupt(int) { g_interrupted = true; }
long long nowMs() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(steady_clock::now().time_since_epoch()).count();
}
}  // namespace

GlobalOptions& globals() {
  static GlobalOptions g;
  return g;
}

int& exitCode() {
  static int code = 0;
  return code;
}

void installInterruptHandler() { std::signal(SIGINT, onInterrupt); }

ProgressBar::ProgressBar(std::string task)
    : task_(std::move(task)), draw_(!globals().quiet && ::isatty(STDERR_FILENO)) {}

ProgressBar::~ProgressBar() {
  if (draw_ && lastDrawn_ >= 0) std::fprintf(stderr, "\r\033[K");
}

void ProgressBar::report(double fraction, const std::string& message) {
  if (!draw_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const long long t = nowMs();
  if (fraction < 1.0 && t - lastTimeMs_ < 100) return;  // ~10 redraws per second at most
  lastTimeMs_ = t;
  lastDrawn_ = fraction;
  const int width = 30, filled = int(fraction * width + 0.5);
  std::string bar(std::size_t(filled), '#');
  bar.resize(std::size_t(width), '.');
  std::fprintf(stderr, "\r\033[K%s [%s] %3d%%  %s", task_.c_str(), bar.c_str(), int(fraction * 100 + 0.5),
               message.substr(0, 60).c_str());
  std::fflush(stderr);
}

bool ProgressBar::cancelRequested() const { return g_interrupted.load(); }

namespace {

int runCaught(const std::function<void()>& body) {
  try {
    body();
    return 0;
  } catch (const Cancelled&) {
    std::fprintf(stderr, "\ndc3dcd: cancelled\n");
    return 130;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "dc3dcd: %s\n", e.what());
    return 2;
  } catch (const Error& e) {
    std::fprintf(stderr, "dc3dcd: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "dc3dcd: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dc3dcd: internal error: %s\n", e.what());
    return 1;
  }
}

}  // namespace

int runGuarded(const std::function<void()>& body) {
  const int code = runCaught(body);
  // One rank of several failed: the others may wait in a collective for it; end them all.
  if (code != 0) ProcessGroup::abortJob(code);
  return code;
}

void addPairPreparationOptions(CLI::App* cmd, PairPreparationOptions& o, bool registerCommand) {
  auto& p = o.preparation;
  auto& r = p.registration;
  const std::string methods = "vertical (median ground dz), icp or gicp (rigid, on ground and planar surfaces; need PCL)";
  o.registerCommand = registerCommand;
  if (registerCommand) {
    p.registerEpochs = true;
    o.method = registrationMethodName(defaultRegistrationMethod());
    cmd->add_option("--method", o.method, methods)->capture_default_str();
  } else {
    // A flag: a bare --register never takes the next argument (an epoch file) as its method;
    // `--register METHOD` reaches it as --register=METHOD (joinRegisterMethods).
    auto* reg = cmd->add_flag("--register", o.method,
                              "[METHOD] Align epoch 2 on epoch 1 first (as dc3dcd register): " + methods + "; bare: " +
                                  registrationMethodName(defaultRegistrationMethod()) +
                                  ". Off: warn when the median ground dz exceeds --offset-warning");
    cmd->add_option("--register-method", o.aliasMethod, "The same as --register METHOD (older spelling)")->needs(reg);
    cmd->add_option("--offset-warning", p.offsetWarning, "Warn above this median ground dz without --register, m (0: no check)")
        ->capture_default_str()->check(CLI::NonNegativeNumber);
  }
  cmd->add_option("--sample-spacing", r.sampleSpacing, "Grid subsampling of the stable points for ICP, m")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--max-correspondence", r.maxCorrespondence, "ICP correspondence distance of the last pass, m (passes at 4x, 2x, 1x)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_flag("--remove-outliers", p.removeOutliers, "Remove statistical outliers from both epochs first (PCL StatisticalOutlierRemoval)");
  cmd->add_option("--outlier-mean-k", p.outlierMeanK, "Neighbours of the outliers' mean distance")->capture_default_str()->check(CLI::Range(2, 1000));
  cmd->add_option("--outlier-std-mul", p.outlierStdMul, "Outlier above mean + this many standard deviations")
      ->capture_default_str()->check(CLI::PositiveNumber);
}

const PairPreparation& resolvePairPreparation(PairPreparationOptions& o) {
  auto& p = o.preparation;
  if (o.registerCommand) {
    p.registration.method = parseRegistrationMethod(o.method, "--method");
  } else if (!o.method.empty()) {  // --register given
    p.registerEpochs = true;
    std::string method = o.method == "true" ? "" : o.method;  // "true": a bare --register (CLI11's flag value)
    if (!o.aliasMethod.empty()) {
      if (!method.empty() && method != o.aliasMethod)
        throw UsageError("--register " + method + " and --register-method " + o.aliasMethod + ": give the method once");
      method = o.aliasMethod;
    }
    if (method.empty()) method = registrationMethodName(defaultRegistrationMethod());
    p.registration.method = parseRegistrationMethod(method, "--register");
  }
  if (p.removeOutliers && !fullRegistrationAvailable())
    throw UsageError("--remove-outliers needs a build with PCL 1.13 (libpcl-dev, StatisticalOutlierRemoval)");
  return p;
}

std::vector<std::string> joinRegisterMethods(int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 0; i < argc; ++i) {
    if (std::string(argv[i]) == "--register" && i + 1 < argc && isRegisterMethodWord(argv[i + 1])) {
      args.push_back(std::string("--register=") + argv[++i]);
      continue;
    }
    args.push_back(argv[i]);
  }
  return args;
}

}  // namespace dc3dcd::cli
