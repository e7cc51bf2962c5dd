#include "common/error.h"

namespace dc3dcd {

void throwFileError(const std::string& path, const std::string& message) {
  throw Error(path + ": " + message);
}

}  // namespace dc3dcd
