// libFuzzer: change-mapping files (readChangeMapping: "mapping" keys and values, the "schema"
// value, inline or a path).
#include "fuzz_support.h"
#include "review/change_mapping.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = dc3dcd::fuzz::writeInput(data, size, ".json");
  dc3dcd::fuzz::expectCleanError([&] { dc3dcd::readChangeMapping(path); });
  return 0;
}
