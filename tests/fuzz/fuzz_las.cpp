// libFuzzer: the LAS reader (header, VLRs, extra bytes, point records) through readCloud and
// inspectCloud (a compressed file goes on to the LAZ reader: fuzz_laz starts from those).
#include "fuzz_support.h"
#include "io/cloud_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = dc3dcd::fuzz::writeInput(data, size, ".las");
  dc3dcd::fuzz::expectCleanError([&] { dc3dcd::readCloud(path); });
  dc3dcd::fuzz::expectCleanError([&] { dc3dcd::inspectCloud(path); });
  return 0;
}
