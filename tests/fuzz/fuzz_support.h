// Shared by the libFuzzer targets: the readers take a path, so each input goes to a file of this
// process (under $TMPDIR, removed at exit) with the extension that picks the reader. Only
// dc3dcd::Error is the expected outcome of a bad input; any other exception escapes, and libFuzzer
// reports it as a crash, as it does a sanitizer error, a hang (-timeout) or an over-allocation
// (-rss_limit_mb / -malloc_limit_mb).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "common/error.h"

namespace dc3dcd::fuzz {

// The file that holds the current input; `extension` with its dot, e.g. ".las".
inline std::string writeInput(const std::uint8_t* data, std::size_t size, const std::string& extension) {
  static std::vector<std::string> written;  // removed at exit
  const char* tmp = std::getenv("TMPDIR");
  const std::string path = std::string(tmp && *tmp ? tmp : "/tmp") + "/dc3dcd-fuzz-" + std::to_string(::getpid()) + extension;
  if (std::find(written.begin(), written.end(), path) == written.end()) {
    if (written.empty())
      std::atexit([] {
        std::error_code ec;
        for (const auto& p : written) std::filesystem::remove(p, ec);
      });
    written.push_back(path);
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  out.close();
  if (!out) std::abort();  // the fuzzer's own temporary folder is broken: stop, don't fuzz nothing
  return path;
}

// Runs `f`, accepting the one clean failure a reader may give.
template <class F>
void expectCleanError(F&& f) {
  try {
    f();
  } catch (const dc3dcd::Error&) {
  }
}

}  // namespace dc3dcd::fuzz
