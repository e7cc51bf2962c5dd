// dc3dcd info FILE...: what a point-cloud file holds (like `pdal info` / `lasinfo`).
#include <cstdio>

#include "cli_support.h"
#include "io/cloud_io.h"

namespace dc3dcd::cli {

void registerInfo(CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "Format, version, point format, counts, bounds, scale/offset, attributes, CRS");
  struct Opts {
    std::vector<std::string> files;
    bool json = false;
  };
  auto opts = std::make_shared<Opts>();
  cmd->add_option("files", opts->files, "LAS, PLY or XYZ/CSV/TXT files")->required()->check(CLI::ExistingFile);
  cmd->add_flag("--json", opts->json, "One JSON object per file on stdout");
  cmd->callback([opts] {
    exitCode() = runGuarded([&] {
      for (const auto& f : opts->files) {
        const CloudInfo info = inspectCloud(f);
        const std::string text = opts->json ? toJson(info) : toText(info);
        std::fwrite(text.data(), 1, text.size(), stdout);
        if (text.empty() || text.back() != '\n') std::fputc('\n', stdout);
      }
    });
  });
}

}  // namespace dc3dcd::cli
