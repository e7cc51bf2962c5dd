// Wall-clock seconds of a step, for the timings the jobs report (steady clock: never jumps).
#pragma once

#include <chrono>

namespace dc3dcd {

inline double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace dc3dcd
