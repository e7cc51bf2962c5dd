#include "common/engine_module.h"

#include <dlfcn.h>

#include <filesystem>

#include "common/resources.h"

namespace dc3dcd {

EngineModule openEngineModule(const std::string& file, const char* entrySymbol, const std::string& absent) {
  EngineModule m;
  const std::string path = (std::filesystem::path(executableDir()) / ".." / "lib" / "dc3dcd" / file).lexically_normal().string();
  if (!std::filesystem::exists(path)) {
    m.why = absent + ": no " + path;
    return m;
  }
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    m.why = path + ": " + dlerror();
    return m;
  }
  m.entry = dlsym(handle, entrySymbol);
  if (!m.entry) m.why = path + ": not a module of this dc3dcd (no " + std::string(entrySymbol) + ")";
  return m;
}

}  // namespace dc3dcd
