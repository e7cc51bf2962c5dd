// Internal to io/: streaming text input shared by the XYZ reader and the ASCII PLY body — a file
// read in fixed-size blocks and handed out line by line (never the whole file in memory), with the
// line number and byte position for error messages and progress — plus field splitting and
// locale-free number parsing (std::from_chars: exact, fast, no locale surprises with ',' decimals).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace dc3dcd::textio {

class LineReader {
 public:
  // Opens `path` at byte `start`; the first line returned is numbered `firstLine`. Lines longer
  // than `maxLineBytes` throw Error (a binary file read as text must not grow the buffer forever).
  // Throws Error naming the file if it cannot be opened.
  LineReader(const std::string& path, std::uint64_t start = 0, std::uint64_t firstLine = 1,
             std::size_t blockBytes = std::size_t(4) << 20,
             std::size_t maxLineBytes = std::size_t(64) << 20);
  ~LineReader();
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  // The next line without its end ("\n" or "\r\n"); false at the end of the file. The view stays
  // valid until the next call.
  bool next(std::string_view& line);
  std::uint64_t lineNumber() const { return line_; }     // of the line last returned (1-based)
  std::uint64_t position() const { return consumed_; }   // bytes consumed, from the file start
  std::uint64_t fileSize() const { return fileSize_; }
  const std::string& path() const { return path_; }

 private:
  bool fill();
  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  std::size_t begin_ = 0, end_ = 0, maxLine_;
  std::uint64_t line_, consumed_, fileSize_ = 0;
  bool eof_ = false;
};

// Byte size of a file; throws Error naming it when it cannot be read.
std::uint64_t fileSizeOf(const std::string& path);

// Commas and runs of spaces/tabs alike separate fields ("1.5, 2.5 3.5\t4"): hand-edited files
// and some exporters mix them. A comma with blanks around it is one separator; ",," still
// delimits an empty field.
inline constexpr char kMixedSeparator = '\x1f';

// Splits `line` into fields. separator ' ' means runs of spaces and tabs (leading and trailing
// ones ignored); ',' ';' split at each separator, fields trimmed of spaces and tabs;
// kMixedSeparator splits at commas and at blank runs.
void splitFields(std::string_view line, char separator, std::vector<std::string_view>& fields);
// The separator a line uses: ';' if it has one, else ',' if it has one (kMixedSeparator when
// blanks also separate values there), else ' ' (whitespace).
char detectSeparator(std::string_view line);
// Splits a data row of a file laid out with `separator` (detectSeparator of its first row): at
// ';' in a ';' file; otherwise commas and blanks are one layout, so a row that mixes them splits
// at both ("6.467, 13.431, 42.366" after rows separated by blanks, "1 2,3" among comma rows).
void splitRow(std::string_view line, char separator, std::vector<std::string_view>& fields);

// Whole-token parses (a leading '+' is accepted); false when the token is not entirely a number.
// parseDouble accepts "nan" and "inf": callers that need finite values check.
bool parseDouble(std::string_view token, double& value);
bool parseInteger(std::string_view token, std::int64_t& value);
inline bool isNumber(std::string_view token) {
  double v;
  return parseDouble(token, v);
}

// A line with no content, or a comment line ("//" or "#" after leading blanks).
bool isBlank(std::string_view line);
bool isComment(std::string_view line);
// The line as it may appear in an error message: at most `maxChars`, control bytes escaped.
std::string quoteForMessage(std::string_view text, std::size_t maxChars = 40);

}  // namespace dc3dcd::textio
