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

// A module whose entry returns a `const Backend*` with a version() that must be `version`.
template <class Backend>
struct LoadedBackend {
  const Backend* backend = nullptr;
  std::string why;
};

template <class Backend>
LoadedBackend<Backend> loadBackend(const char* file, const char* entrySymbol, int version, const std::string& absent) {
  LoadedBackend<Backend> l;
  const EngineModule m = openEngineModule(file, entrySymbol, absent);
  const Backend* b = m.entry ? reinterpret_cast<const Backend* (*)()>(m.entry)() : nullptr;
  if (!m.entry) l.why = m.why;
  else if (!b || b->version() != version)
    l.why = std::string(file) + ": a module of another dc3dcd (" + entrySymbol + " is not of version " + std::to_string(version) + ")";
  else l.backend = b;
  return l;
}

}  // namespace dc3dcd
