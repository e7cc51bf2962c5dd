// libFuzzer: the text reader (separator and header sniffing, number parsing) through readCloud
// and inspectCloud.
#include "fuzz_support.h"
#include "io/cloud_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = dc3dcd::fuzz::writeInput(data, size, ".xyz");
  dc3dcd::fuzz::expectCleanError([&] { dc3dcd::readCloud(path); });
  dc3dcd::fuzz::expectCleanError([&] { dc3dcd::inspectCloud(path); });
  return 0;
}
