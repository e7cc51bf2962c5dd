// The small progress interface every long operation in core takes (architecture.md, "Long
// operations"): report a fraction and a message, check for cancellation. The UI adapts it to Qt
// signals from a worker thread; the CLI draws a bar on stderr. Implementations must be thread-safe
// for report() and cancelRequested(): parallel loops call them from worker threads.
#pragma once

#include <string>

namespace dc3dcd {

class Progress {
 public:
  virtual ~Progress() = default;
  // fraction in [0, 1] of the whole operation this object stands for.
  virtual void report(double fraction, const std::string& message) = 0;
  virtual bool cancelRequested() const { return false; }
  // Throws Cancelled when the user asked to stop.
  void checkCancel() const;
};

// A Progress that ignores reports and never cancels.
Progress& noProgress();

// Maps [0, 1] of a sub-step onto [begin, end] of a parent, so a step can report on its own scale.
class SubProgress : public Progress {
 public:
  SubProgress(Progress& parent, double begin, double end) : parent_(parent), begin_(begin), end_(end) {}
  void report(double fraction, const std::string& message) override;
  bool cancelRequested() const override { return parent_.cancelRequested(); }

 private:
  Progress& parent_;
  double begin_, end_;
};

}  // namespace dc3dcd
