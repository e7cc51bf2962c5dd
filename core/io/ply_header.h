// Internal to io/: the header of a PLY file — storage, elements, their properties — parsed and
// validated against the file size before anything is allocated (shared by readPly and `info`).
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "cloud/attribute.h"

namespace dc3dcd::ply {

enum class Storage { Ascii, BinaryLittleEndian, BinaryBigEndian };
const char* storageName(Storage s);  // "ascii", "binary_little_endian", "binary_big_endian"

struct Property {
  std::string name;
  ScalarType type = ScalarType::Float32;       // the item type for a list
  bool isList = false;
  ScalarType countType = ScalarType::UInt8;    // lists only
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  bool hasLists() const;
  // Bytes of one binary record: exact without lists, a lower bound with them (empty lists).
  std::size_t minRecordBytes() const;
  int find(const std::string& propertyName) const;  // index, or -1
};

struct Header {
  Storage storage = Storage::Ascii;
  std::string version;
  std::vector<Element> elements;
  std::vector<std::string> comments;  // comment and obj_info lines, as written
  std::vector<std::string> warnings;  // header oddities accepted (bare text lines), to log
  std::uint64_t bodyOffset = 0;       // first byte after "end_header\n"
  std::uint64_t headerLines = 0;      // number of the end_header line
  std::uint64_t fileSize = 0;
  int pointElement = -1;              // index of the element holding the points
  int axis[3] = {-1, -1, -1};         // property indices of x, y, z in it
  const Element& points() const { return elements[std::size_t(pointElement)]; }
};

// Parses and validates the header: first line "ply", a known format, known types, an element
// `vertex` or `params` (else the only element with x, y, z) that has x, y and z, and element
// counts the file size can hold. Throws Error "<path>: <problem>" otherwise.
Header readHeader(const std::string& path);

// The PLY type name written for a scalar type (uchar, short, float, ...; 64-bit as int64/uint64).
const char* typeName(ScalarType t);

// Binary PLY bodies are byte-swapped when their endianness differs from the host's.
inline bool hostIsBigEndian() {
  const std::uint16_t one = 1;
  std::uint8_t first;
  std::memcpy(&first, &one, 1);
  return first == 0;
}

}  // namespace dc3dcd::ply
