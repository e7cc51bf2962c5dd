// A shared module of this dc3dcd (<exe>/../lib/dc3dcd/<file>, the build tree and an install alike)
// that an optional library lives in (OpenCV for the forest, GDAL for GeoTIFF), opened with dlopen
// on first use so that only the commands that need the library load it. The module exports one C
// function returning its backend; the caller keeps the result in a function-local static.
#pragma once

#include <string>

namespace dc3dcd {

struct EngineModule {
  void* entry = nullptr;  // the exported function, nullptr when the module could not be opened
  std::string why;        // why not, for the caller's error message
};

// `absent`: what to say when the file is not there (the build left the module out).
EngineModule openEngineModule(const std::string& file, const char* entrySymbol, const std::string& absent);

}  // namespace dc3dcd
