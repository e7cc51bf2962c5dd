#include "review/work_folder.h"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "common/error.h"

namespace dc3dcd {

namespace fs = std::filesystem;

namespace {

// FNV-1a: a stable key across runs and builds (std::hash is neither promised).
std::uint64_t pathKey(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string absoluteOf(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  return ec ? fs::absolute(path).lexically_normal().string() : p.string();
}

std::string envOr(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : std::string();
}

}  // namespace

std::string perUserWorkRoot() {
  if (std::string d = envOr("DC3DCD_WORK_DIR"); !d.empty()) return d;
  if (std::string d = envOr("XDG_DATA_HOME"); !d.empty()) return (fs::path(d) / "dc3dcd" / "work").string();
  if (std::string d = envOr("HOME"); !d.empty()) return (fs::path(d) / ".local" / "share" / "dc3dcd" / "work").string();
  return (fs::temp_directory_path() / "dc3dcd-work").string();
}

std::string workFolderFor(const std::string& epoch2Path, bool besideWritable, const std::string& perUserRoot) {
  const std::string abs = absoluteOf(epoch2Path);
  if (besideWritable) return fs::path(abs).parent_path().string();
  char key[17];
  std::snprintf(key, sizeof key, "%016llx", static_cast<unsigned long long>(pathKey(abs)));
  return (fs::path(perUserRoot) / (fs::path(abs).stem().string() + "-" + key)).string();
}

std::string workFolderFor(const std::string& epoch2Path) {
  const std::string beside = fs::path(absoluteOf(epoch2Path)).parent_path().string();
  // $DC3DCD_WORK_DIR set: the analyst wants the derived files there, even beside writable data.
  // access() answers EROFS for a read-only mount and EACCES for a folder we may not write.
  const bool writable = envOr("DC3DCD_WORK_DIR").empty() && ::access(beside.c_str(), W_OK) == 0;
  const std::string folder = workFolderFor(epoch2Path, writable, perUserWorkRoot());
  if (!writable) {
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) throwFileError(folder, "cannot create the studio's work folder (" + ec.message() + "); set DC3DCD_WORK_DIR");
  }
  return folder;
}

std::string firstFreeNumbered(const std::string& stem, const std::vector<std::string>& extensions) {
  for (int n = 1;; ++n) {
    const std::string candidate = stem + "-" + std::to_string(n);
    bool taken = false;
    for (const auto& ext : extensions) taken = taken || fs::exists(candidate + ext);
    if (!taken) return candidate;
  }
}

}  // namespace dc3dcd
