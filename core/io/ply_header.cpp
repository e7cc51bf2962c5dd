#include "io/ply_header.h"

#include <cctype>
#include <optional>

#include "common/error.h"
#include "io/reader_support.h"
#include "io/text_scan.h"

namespace dc3dcd::ply {

const char* storageName(Storage s) {
  switch (s) {
    case Storage::Ascii: return "ascii";
    case Storage::BinaryLittleEndian: return "binary_little_endian";
    case Storage::BinaryBigEndian: return "binary_big_endian";
  }
  return "?";
}

const char* typeName(ScalarType t) {
  switch (t) {
    case ScalarType::Int8: return "char";
    case ScalarType::UInt8: return "uchar";
    case ScalarType::Int16: return "short";
    case ScalarType::UInt16: return "ushort";
    case ScalarType::Int32: return "int";
    case ScalarType::UInt32: return "uint";
    case ScalarType::Int64: return "int64";
    case ScalarType::UInt64: return "uint64";
    case ScalarType::Float32: return "float";
    case ScalarType::Float64: return "double";
  }
  return "?";
}

bool Element::hasLists() const {
  for (const auto& p : properties)
    if (p.isList) return true;
  return false;
}

std::size_t Element::minRecordBytes() const {
  std::size_t n = 0;
  for (const auto& p : properties) n += scalarSize(p.isList ? p.countType : p.type);
  return n;
}

int Element::find(const std::string& propertyName) const {
  for (std::size_t i = 0; i < properties.size(); ++i)
    if (properties[i].name == propertyName) return int(i);
  return -1;
}

namespace {

// Both the classic names and the sized aliases of the PLY specification (64-bit ones are an
// extension some writers use).
std::optional<ScalarType> parseType(std::string_view t) {
  using T = ScalarType;
  if (t == "char" || t == "int8") return T::Int8;
  if (t == "uchar" || t == "uint8") return T::UInt8;
  if (t == "short" || t == "int16") return T::Int16;
  if (t == "ushort" || t == "uint16") return T::UInt16;
  if (t == "int" || t == "int32") return T::Int32;
  if (t == "uint" || t == "uint32") return T::UInt32;
  if (t == "int64") return T::Int64;
  if (t == "uint64") return T::UInt64;
  if (t == "float" || t == "float32") return T::Float32;
  if (t == "double" || t == "float64") return T::Float64;
  return std::nullopt;
}

class HeaderParser {
 public:
  explicit HeaderParser(const std::string& path)
      : path_(path), lines_(path, 0, 1, std::size_t(64) << 10, std::size_t(1) << 20) {}

  Header parse() {
    h_.fileSize = lines_.fileSize();
    if (h_.fileSize == 0) throwFileError(path_, "empty file");
    std::string_view line;
    if (!lines_.next(line) || trimmed(line) != "ply")
      throwFileError(path_, "not a PLY file: the first line is '" + textio::quoteForMessage(line) +
                                "' instead of 'ply'");
    bool sawFormat = false, sawEnd = false;
    std::vector<std::string_view> f;
    while (lines_.next(line)) {
      textio::splitFields(line, ' ', f);
      if (f.empty()) continue;
      const std::string_view key = f[0];
      if (key == "comment" || key == "obj_info") {
        h_.comments.emplace_back(trimmed(line));
      } else if (key == "format") {
        parseFormat(f);
        sawFormat = true;
      } else if (key == "element") {
        if (!sawFormat) fail("the element line comes before the format line");
        parseElement(f);
      } else if (key == "property") {
        parseProperty(f);
      } else if (key == "end_header") {
        sawEnd = true;
        break;
      } else if (h_.elements.empty() && isBareText(line)) {
        // Old writers (Blender 2.4x) put a free text line near the top without "comment". Only
        // before the first element: later, a damaged element or property line taken for text
        // would silently change the record layout.
        h_.comments.emplace_back(trimmed(line));
        if (firstBareLine_ == 0) firstBareLine_ = lines_.lineNumber();
        h_.warnings.push_back("PLY header line " + std::to_string(lines_.lineNumber()) +
                              " is text without a keyword ('" + textio::quoteForMessage(line) +
                              "'): read as a comment");
      } else {
        fail("expected a header line (format, element, property, comment, obj_info, end_header), "
             "found '" + textio::quoteForMessage(line) + "' (header without end_header?)");
      }
    }
    if (!sawEnd) throwFileError(path_, "the PLY header has no end_header line" + bareTextNote());
    if (!sawFormat) throwFileError(path_, "the PLY header has no format line");
    h_.bodyOffset = lines_.position();
    h_.headerLines = lines_.lineNumber();
    choosePointElement();
    checkSizes();
    return std::move(h_);
  }

 private:
  static std::string_view trimmed(std::string_view s) {
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    return s;
  }

  // A line of words, not data: starts with a letter, printable throughout. A body reached
  // without end_header starts with a number or a binary byte and still fails below.
  static bool isBareText(std::string_view line) {
    line = trimmed(line);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty() || !std::isalpha(static_cast<unsigned char>(line.front()))) return false;
    for (char c : line)
      if (static_cast<unsigned char>(c) < 32 && c != '\t') return false;
      else if (static_cast<unsigned char>(c) >= 127) return false;
    return true;
  }

  // A misspelt keyword ("end_headex") passes for a bare text line: say so when the header fails.
  std::string bareTextNote() const {
    if (firstBareLine_ == 0) return "";
    return (std::string("; line ") + std::to_string(firstBareLine_) + " was read as a bare text line");
  }

  [[noreturn]] void fail(const std::string& what) const {
    throwFileError(path_, "PLY header line " + std::to_string(lines_.lineNumber()) + ": " + what +
                              bareTextNote());
  }

  void parseFormat(const std::vector<std::string_view>& f) {
    if (f.size() < 2) fail("the format line names no format");
    const std::string_view s = f[1];
    if (s == "ascii") h_.storage = Storage::Ascii;
    else if (s == "binary_little_endian") h_.storage = Storage::BinaryLittleEndian;
    else if (s == "binary_big_endian") h_.storage = Storage::BinaryBigEndian;
    else
      fail("unknown format '" + textio::quoteForMessage(s) +
           "' (expected ascii, binary_little_endian or binary_big_endian)");
    h_.version = f.size() > 2 ? std::string(f[2]) : "1.0";
  }

  void parseElement(const std::vector<std::string_view>& f) {
    if (f.size() != 3) fail("expected 'element <name> <count>'");
    std::int64_t count = -1;
    if (!textio::parseInteger(f[2], count) || count < 0)
      fail("element '" + std::string(f[1]) + "' has an invalid count '" +
           textio::quoteForMessage(f[2]) + "'");
    Element e;
    e.name = std::string(f[1]);
    e.count = std::uint64_t(count);
    h_.elements.push_back(std::move(e));
  }

  ScalarType type(std::string_view t, std::string_view property) const {
    if (auto st = parseType(t)) return *st;
    fail("unknown property type '" + textio::quoteForMessage(t) + "' of property '" +
         std::string(property) + "' (expected char, uchar, short, ushort, int, uint, float, double "
         "or int8, uint8, int16, uint16, int32, uint32, float32, float64)");
  }

  void parseProperty(const std::vector<std::string_view>& f) {
    if (h_.elements.empty()) fail("a property line comes before any element line");
    Property p;
    if (f.size() >= 2 && f[1] == "list") {
      if (f.size() != 5) fail("expected 'property list <count type> <item type> <name>'");
      p.isList = true;
      p.countType = type(f[2], f[4]);
      if (isFloatingPoint(p.countType))
        fail("the count type of list '" + std::string(f[4]) + "' is not an integer type");
      p.type = type(f[3], f[4]);
      p.name = std::string(f[4]);
    } else {
      if (f.size() != 3) fail("expected 'property <type> <name>'");
      p.type = type(f[1], f[2]);
      p.name = std::string(f[2]);
    }
    Element& e = h_.elements.back();
    if (e.find(p.name) >= 0) fail("element '" + e.name + "' has two properties named '" + p.name + "'");
    e.properties.push_back(std::move(p));
  }

  void choosePointElement() {
    for (std::size_t i = 0; i < h_.elements.size() && h_.pointElement < 0; ++i)
      if (h_.elements[i].name == "vertex" || h_.elements[i].name == "params") h_.pointElement = int(i);
    for (std::size_t i = 0; i < h_.elements.size() && h_.pointElement < 0; ++i)
      if (h_.elements[i].find("x") >= 0 && h_.elements[i].find("y") >= 0 && h_.elements[i].find("z") >= 0)
        h_.pointElement = int(i);
    if (h_.pointElement < 0) throwFileError(path_, "the PLY header has no 'vertex' or 'params' element");
    const Element& e = h_.points();
    const char* names[3] = {"x", "y", "z"};
    for (int d = 0; d < 3; ++d) {
      h_.axis[d] = e.find(names[d]);
      if (h_.axis[d] < 0)
        throwFileError(path_, "element '" + e.name + "' has no '" + names[d] + "' property");
      if (e.properties[std::size_t(h_.axis[d])].isList)
        throwFileError(path_, "property '" + std::string(names[d]) + "' of element '" + e.name +
                                  "' is a list, not a coordinate");
    }
  }

  // Every element up to the point element must fit in the bytes after the header: a corrupt or
  // absurd count is reported here, before anything is allocated for it.
  void checkSizes() const {
    const bool ascii = h_.storage == Storage::Ascii;
    const std::uint64_t available = h_.fileSize - h_.bodyOffset;
    const std::uint64_t slack = ascii ? 1 : 0;  // the last text value may lack its line end
    std::uint64_t needed = 0;                   // never more than available + slack
    bool exact = true;                          // all records so far have a fixed size
    for (int i = 0; i <= h_.pointElement; ++i) {
      const Element& e = h_.elements[std::size_t(i)];
      // As text, every value takes at least one character and one separator.
      const std::uint64_t perRecord = ascii ? 2 * e.properties.size() : e.minRecordBytes();
      const std::uint64_t left = available + slack - needed;
      if (perRecord > 0 && e.count > left / perRecord) {
        const std::string found = std::to_string(left - std::min(left, slack));
        if (!ascii && exact && !e.hasLists())
          throwFileError(path_, "truncated binary body: expected " + bytesFor(e, perRecord) +
                                    " for " + std::to_string(e.count) + " records of element '" +
                                    e.name + "', found " + found);
        throwFileError(path_, "element '" + e.name + "' declares " + std::to_string(e.count) +
                                  " records (at least " + bytesFor(e, perRecord) + " as " +
                                  storageName(h_.storage) + "), but only " + found +
                                  " bytes are left in the file (truncated file or corrupt count)");
      }
      needed += e.count * perRecord;
      exact = exact && !e.hasLists();
    }
  }

  static std::string bytesFor(const Element& e, std::uint64_t perRecord) {
    return readers::product(e.count, perRecord) + " bytes";
  }

  std::string path_;
  textio::LineReader lines_;
  Header h_;
  std::uint64_t firstBareLine_ = 0;
};

}  // namespace

Header readHeader(const std::string& path) { return HeaderParser(path).parse(); }

}  // namespace dc3dcd::ply
