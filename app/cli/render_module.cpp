// dc3dcd-render.so: `dc3dcd render` (VTK), loaded only when it is asked for (command_modules.h).
#include "cli_support.h"

namespace dc3dcd::cli {
void registerRender(CLI::App& app);
}

extern "C" __attribute__((visibility("default"))) void dc3dcd_register_render_command(CLI::App* app) {
  dc3dcd::cli::registerRender(*app);
}
