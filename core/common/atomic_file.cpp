#include "common/atomic_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include "common/error.h"

namespace dc3dcd {

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  // A unique suffix so two processes writing the same output never share a temporary.
  std::random_device rd;
  tmp_ = path_ + ".tmp-" + std::to_string(rd());
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) throwFileError(path_, std::string("cannot open for writing: ") + std::strerror(errno));
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::remove(tmp_.c_str());
  }
}

void AtomicFile::commit() {
  out_.flush();
  if (!out_) throwFileError(path_, "write failed (disk full?)");
  out_.close();
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) throwFileError(path_, "cannot rename temporary file into place: " + ec.message());
  committed_ = true;
}

void prepareOutput(const std::string& path) {
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::error_code failed;
  if (!folder.empty() && !std::filesystem::is_directory(folder)) std::filesystem::create_directories(folder, failed);
  if (failed) throwFileError(path, "cannot make its folder: " + failed.message());
  const AtomicFile probe(path);  // its temporary beside the target, removed uncommitted
}

void writeTextFileAtomically(const std::string& path, const std::string& text) {
  AtomicFile file(path);
  file.stream() << text;
  file.commit();
}

}  // namespace dc3dcd
