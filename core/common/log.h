// Minimal thread-safe logging to stderr. Readers warn through it (e.g. "waveform data ignored"),
// commands log their seed and configuration. The UI can install a sink to show messages itself.
#pragma once

#include <functional>
#include <string>

namespace dc3dcd {

enum class LogLevel { Debug = 0, Info = 1, Warning = 2, Error = 3, Silent = 4 };

void setLogLevel(LogLevel level);
LogLevel logLevel();
// Replaces the stderr sink (nullptr restores it).
void setLogSink(std::function<void(LogLevel, const std::string&)> sink);

void logMessage(LogLevel level, const std::string& message);
inline void logDebug(const std::string& m) { logMessage(LogLevel::Debug, m); }
inline void logInfo(const std::string& m) { logMessage(LogLevel::Info, m); }
inline void logWarning(const std::string& m) { logMessage(LogLevel::Warning, m); }

}  // namespace dc3dcd
