#include "common/progress.h"

#include <algorithm>

#include "common/error.h"

namespace dc3dcd {

void Progress::checkCancel() const {
  if (cancelRequested()) throw Cancelled();
}

namespace {
class NullProgress final : public Progress {
 public:
  void report(double, const std::string&) override {}
};
}  // namespace

Progress& noProgress() {
  static NullProgress instance;
  return instance;
}

void SubProgress::report(double fraction, const std::string& message) {
  fraction = std::clamp(fraction, 0.0, 1.0);
  parent_.report(begin_ + (end_ - begin_) * fraction, message);
}

}  // namespace dc3dcd
