// The folder of the data files dc3dcd ships (presets/, kernels/, schemas/), found the same way by
// every binary: $DC3DCD_RESOURCES_DIR when set, else <folder of the executable>/../share/dc3dcd —
// an install (`cmake --install`, the .deb) and the build tree alike, where the build links
// <build>/share/dc3dcd to the source tree's resources/. No path is compiled in, so an installed
// tree keeps working when moved or copied elsewhere.
#pragma once

#include <string>

namespace dc3dcd {

std::string resourcesDir();

// resourcesDir()/relative, e.g. resourcePath("presets").
std::string resourcePath(const std::string& relative);

// The folder of the running executable (/proc/self/exe), "" when it cannot be read.
std::string executableDir();

}  // namespace dc3dcd
