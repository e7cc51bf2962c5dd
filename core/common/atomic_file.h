// Outputs are written to a temporary file beside the target and renamed into place on commit()
// (architecture.md, "Outputs"): a crash or an exception never leaves half a file under the final
// name. Destroying an uncommitted AtomicFile removes the temporary.
#pragma once

#include <fstream>
#include <string>

namespace dc3dcd {

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ofstream& stream() { return out_; }
  const std::string& path() const { return path_; }
  const std::string& temporaryPath() const { return tmp_; }
  // Flushes, checks the stream, renames into place. Throws Error naming the file on failure.
  void commit();

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

// Makes `path`'s folder where it is missing and throws Error naming `path` when it cannot be
// written there (a read-only folder, a file in the way): asked before a long job, so that it
// fails at once and not at its first output.
void prepareOutput(const std::string& path);

// Writes a whole text file atomically.
void writeTextFileAtomically(const std::string& path, const std::string& text);

}  // namespace dc3dcd
