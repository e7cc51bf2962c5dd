// What kind of point cloud file a path names, by its name alone: the one place that reads a
// path's extension (case-insensitive: "SCAN.LAZ" is LAZ). The readers trust a file's first bytes
// over its name (cloud_io.h: sniffFormat); the name decides the output format and between text
// formats.
#pragma once

#include <string>

namespace dc3dcd {

enum class FileFormat { Unknown, Las, Laz, Ply, Xyz };

const char* formatName(FileFormat f);  // "LAS", "LAZ", "PLY", "XYZ"
// The extensions formatFromExtension knows, for messages: ".las, .ply, .xyz, ...".
extern const char* const kSupportedExtensions;

// The path's extension lower-cased, with its dot (".laz"); empty when the name has none.
std::string lowerExtension(const std::string& path);
// .las .laz .ply, and the text formats .xyz .txt .csv .asc .pts; Unknown otherwise.
FileFormat formatFromExtension(const std::string& path);

}  // namespace dc3dcd
