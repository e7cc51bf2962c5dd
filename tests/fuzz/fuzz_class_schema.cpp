// libFuzzer: class schema files (ClassSchema::fromJsonFile: names, codes, colours, hotkeys).
#include <nlohmann/json.hpp>

#include "eval/class_schema.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = dc3dcd::fuzz::writeInput(data, size, ".json");
  dc3dcd::fuzz::expectCleanError([&] {
    const dc3dcd::ClassSchema s = dc3dcd::ClassSchema::fromJsonFile(path);
    // What was accepted must write out and read back the same.
    if (dc3dcd::ClassSchema::fromJson(s.toJson()).toJson() != s.toJson()) std::abort();
  });
  return 0;
}
