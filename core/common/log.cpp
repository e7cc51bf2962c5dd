#include "common/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace dc3dcd {

namespace {
std::atomic<int> g_level{int(LogLevel::Info)};
std::mutex g_mutex;
std::function<void(LogLevel, const std::string&)> g_sink;
}  // namespace

void setLogLevel(LogLevel level) { g_level = int(level); }
LogLevel logLevel() { return LogLevel(g_level.load()); }

void setLogSink(std::function<void(LogLevel, const std::string&)> sink) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_sink = std::move(sink);
}

void logMessage(LogLevel level, const std::string& message) {
  if (int(level) < g_level.load()) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_sink) {
    g_sink(level, message);
    return;
  }
  const char* tag = level == LogLevel::Warning ? "warning: " : level == LogLevel::Error ? "error: " : "";
  std::fprintf(stderr, "%s%s\n", tag, message.c_str());
}

}  // namespace dc3dcd
