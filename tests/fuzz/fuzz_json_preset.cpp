// libFuzzer: model presets (ModelConfig::fromJson). core/nn is a Torch library; model_config.cpp
// itself needs no Torch, so this target compiles that one file (tests/fuzz/CMakeLists.txt).
#include "fuzz_support.h"
#include "nn/model_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  dc3dcd::fuzz::expectCleanError([&] { dc3dcd::ModelConfig::fromJson(text, "fuzz preset"); });
  return 0;
}
