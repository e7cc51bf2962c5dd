// libFuzzer: the LAZ reader (chunk table, arithmetic decoder, point10/point14 items) through
// readCloud and inspectCloud, seeded with compressed files only (fuzz_las covers the header side).
#include "fuzz_support.h"
#include "io/cloud_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = dc3dcd::fuzz::writeInput(data, size, ".laz");
  dc3dcd::fuzz::expectCleanError([&] { dc3dcd::readCloud(path); });
  dc3dcd::fuzz::expectCleanError([&] { dc3dcd::inspectCloud(path); });
  return 0;
}
