#include "common/resources.h"

#include <cstdlib>
#include <filesystem>

namespace dc3dcd {

namespace fs = std::filesystem;

std::string executableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

std::string resourcesDir() {
  if (const char* env = std::getenv("DC3DCD_RESOURCES_DIR"); env && *env) return env;
  const std::string dir = executableDir();
  if (dir.empty()) return "share/dc3dcd";
  return (fs::path(dir) / ".." / "share" / "dc3dcd").lexically_normal().string();
}

std::string resourcePath(const std::string& relative) { return (fs::path(resourcesDir()) / relative).string(); }

}  // namespace dc3dcd
