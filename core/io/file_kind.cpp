#include "io/file_kind.h"

#include <cctype>
#include <filesystem>

namespace dc3dcd {

const char* const kSupportedExtensions = ".las, .ply, .xyz, .txt, .csv, .asc, .pts, .laz";

const char* formatName(FileFormat f) {
  switch (f) {
    case FileFormat::Las: return "LAS";
    case FileFormat::Laz: return "LAZ";
    case FileFormat::Ply: return "PLY";
    case FileFormat::Xyz: return "XYZ";
    case FileFormat::Unknown: break;
  }
  return "unknown";
}

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

FileFormat formatFromExtension(const std::string& path) {
  const std::string ext = lowerExtension(path);
  if (ext == ".las") return FileFormat::Las;
  if (ext == ".laz") return FileFormat::Laz;
  if (ext == ".ply") return FileFormat::Ply;
  if (ext == ".xyz" || ext == ".txt" || ext == ".csv" || ext == ".asc" || ext == ".pts") return FileFormat::Xyz;
  return FileFormat::Unknown;
}

}  // namespace dc3dcd
