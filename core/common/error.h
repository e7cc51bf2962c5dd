// The project's one error type (see architecture.md, "Errors"): every failure a user can act on is
// thrown as dc3dcd::Error with a message that names the file and the problem (field, byte offset,
// expected vs found). The CLI maps Error to exit 1, UsageError to 2, Cancelled to 130.
#pragma once

#include <stdexcept>
#include <string>

namespace dc3dcd {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A wrong option or argument combination: exit code 2.
class UsageError : public Error {
 public:
  using Error::Error;
};

// The user asked to stop (Ctrl+C, Cancel button): outputs are not half-written.
class Cancelled : public Error {
 public:
  Cancelled() : Error("cancelled") {}
};

// "path: message" — the one-line form every file-related error takes.
[[noreturn]] void throwFileError(const std::string& path, const std::string& message);

}  // namespace dc3dcd
