#include "io/text_scan.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>

#include "common/error.h"

namespace dc3dcd::textio {

std::uint64_t fileSizeOf(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throwFileError(path, "cannot read: " + ec.message());
  return size;
}

LineReader::LineReader(const std::string& path, std::uint64_t start, std::uint64_t firstLine,
                       std::size_t blockBytes, std::size_t maxLineBytes)
    : path_(path), maxLine_(maxLineBytes), line_(firstLine - 1), consumed_(start) {
  fileSize_ = fileSizeOf(path);
  // No bigger than the file (+1 to see its end): a zeroed 4 MiB block per file made every small
  // file pay for it (the XYZ fuzzer ran 3 inputs/s); fill() still grows it for a longer line.
  const std::uint64_t left = fileSize_ > start ? fileSize_ - start : 0;
  buffer_.resize(std::size_t(std::min<std::uint64_t>(left + 1, std::max<std::size_t>(blockBytes, 1))));
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) throwFileError(path, std::string("cannot open: ") + std::strerror(errno));
  if (start > 0 && std::fseek(file_, long(start), SEEK_SET) != 0)
    throwFileError(path, "cannot seek to byte " + std::to_string(start));
}

LineReader::~LineReader() {
  if (file_) std::fclose(file_);
}

// Moves the unread tail to the front and appends one block; grows the buffer when a single line
// fills it. False when nothing more could be read.
bool LineReader::fill() {
  if (eof_) return false;
  if (begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  if (end_ == buffer_.size()) {
    if (buffer_.size() >= maxLine_)
      throwFileError(path_, "line " + std::to_string(line_ + 1) + " is longer than " +
                                std::to_string(maxLine_) + " bytes (not a text file?)");
    buffer_.resize(std::min(buffer_.size() * 2, maxLine_));
  }
  const std::size_t got = std::fread(buffer_.data() + end_, 1, buffer_.size() - end_, file_);
  if (got == 0) {
    if (std::ferror(file_)) throwFileError(path_, "read error after byte " + std::to_string(consumed_));
    eof_ = true;
    return false;
  }
  end_ += got;
  return true;
}

bool LineReader::next(std::string_view& line) {
  for (;;) {
    const char* b = buffer_.data() + begin_;
    const void* nl = std::memchr(b, '\n', end_ - begin_);
    if (nl || (eof_ && begin_ < end_)) {
      const char* e = nl ? static_cast<const char*>(nl) : buffer_.data() + end_;
      const std::size_t taken = std::size_t(e - b) + (nl ? 1 : 0);
      std::size_t len = std::size_t(e - b);
      if (len > 0 && b[len - 1] == '\r') --len;
      line = std::string_view(b, len);
      begin_ += taken;
      consumed_ += taken;
      ++line_;
      return true;
    }
    if (!fill() && begin_ >= end_) return false;
  }
}

void splitFields(std::string_view line, char separator, std::vector<std::string_view>& fields) {
  fields.clear();
  const char* p = line.data();
  const char* end = p + line.size();
  auto blank = [](char c) { return c == ' ' || c == '\t'; };
  if (separator == kMixedSeparator) {
    while (p < end && blank(*p)) ++p;
    if (p == end) return;
    for (;;) {
      const char* s = p;
      while (p < end && !blank(*p) && *p != ',') ++p;
      fields.emplace_back(s, std::size_t(p - s));
      while (p < end && blank(*p)) ++p;
      if (p == end) return;
      if (*p == ',') {  // one comma (with the blanks after it) ends this field
        ++p;
        while (p < end && blank(*p)) ++p;
        if (p == end) {  // a trailing comma delimits an empty last field, as with ','
          fields.emplace_back(p, 0);
          return;
        }
      }
    }
  }
  if (separator == ' ' || separator == '\t') {
    while (p < end) {
      while (p < end && blank(*p)) ++p;
      if (p == end) break;
      const char* s = p;
      while (p < end && !blank(*p)) ++p;
      fields.emplace_back(s, std::size_t(p - s));
    }
    return;
  }
  for (;;) {
    const char* s = p;
    while (p < end && *p != separator) ++p;
    const char* e = p;
    while (s < e && blank(*s)) ++s;
    while (e > s && blank(e[-1])) --e;
    fields.emplace_back(s, std::size_t(e - s));
    if (p == end) break;
    ++p;
  }
}

char detectSeparator(std::string_view line) {
  if (line.find(';') != std::string_view::npos) return ';';
  if (line.find(',') == std::string_view::npos) return ' ';
  std::vector<std::string_view> f;
  splitFields(line, ',', f);
  for (std::string_view t : f)
    if (t.find_first_of(" \t") != std::string_view::npos) return kMixedSeparator;
  return ',';
}

void splitRow(std::string_view line, char separator, std::vector<std::string_view>& fields) {
  if (separator == ';' || separator == kMixedSeparator) return splitFields(line, separator, fields);
  if (separator != ',') return splitFields(line, line.find(',') == std::string_view::npos ? ' ' : kMixedSeparator, fields);
  splitFields(line, ',', fields);
  for (std::string_view t : fields)
    if (t.find_first_of(" \t") != std::string_view::npos) return splitFields(line, kMixedSeparator, fields);
}

bool parseDouble(std::string_view t, double& value) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), value);
  // from_chars reports out-of-range (1e999) as an error: a value too big for a double is not data.
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

bool parseInteger(std::string_view t, std::int64_t& value) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), value);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

bool isBlank(std::string_view line) {
  for (char c : line)
    if (c != ' ' && c != '\t' && c != '\r') return false;
  return true;
}

bool isComment(std::string_view line) {
  std::size_t i = 0;
  while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
  line.remove_prefix(i);
  return (!line.empty() && line[0] == '#') || (line.size() >= 2 && line[0] == '/' && line[1] == '/');
}

std::string quoteForMessage(std::string_view text, std::size_t maxChars) {
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < maxChars; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 32 && c < 127) {
      out += char(c);
    } else {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  if (text.size() > maxChars) out += "...";
  return out;
}

}  // namespace dc3dcd::textio
