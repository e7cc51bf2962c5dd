// The benchmarks' settings come from the environment (the harness reads argv as a case filter):
// a variable's text and comma-separated lists of values. Header-only, benchmarks only.
#pragma once

#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace dc3dcd::test {

// The variable's value, or `fallback` when it is unset or empty.
inline std::string envText(const char* name, const std::string& fallback = "") {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

// "1,2,3" → {1, 2, 3}.
template <class T>
std::vector<T> commaList(const std::string& text) {
  std::vector<T> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    std::stringstream v(item);
    T x;
    v >> x;
    out.push_back(x);
  }
  return out;
}

// The variable as a list, or `fallback` when it is unset or empty.
template <class T>
std::vector<T> envList(const char* name, std::vector<T> fallback) {
  const std::string v = envText(name);
  return v.empty() ? fallback : commaList<T>(v);
}

}  // namespace dc3dcd::test
