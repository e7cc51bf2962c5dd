// libFuzzer: review session files (ReviewSession::load: mapping, history, cursor, view). The
// session's own autosave path is the fuzz input's; load() reads it and writes nothing.
#include "fuzz_support.h"
#include "review/review_session.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = dc3dcd::fuzz::writeInput(data, size, ".session.json");
  dc3dcd::fuzz::expectCleanError([&] { dc3dcd::ReviewSession::load(path); });
  return 0;
}
