// dc3dcd convert IN OUT: LAS <-> PLY <-> XYZ, attributes kept; output format by extension.
#include "cli_support.h"
#include "common/log.h"
#include "io/cloud_io.h"

namespace dc3dcd::cli {

void registerConvert(CLI::App& app) {
  auto* cmd = app.add_subcommand("convert", "Convert between LAS, PLY and XYZ/CSV/TXT (format by extension), keeping attributes");
  struct Opts {
    std::string in, out;
    int lasMinor = 0, pointFormat = -1;
    double scale = 0;
    bool plyAscii = false;
    std::string plyElement;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("input", o->in, "Input file (format sniffed from its content)")->required()->check(CLI::ExistingFile);
  cmd->add_option("output", o->out, "Output file: .las .ply .xyz .txt .csv")->required();
  cmd->add_option("--las-version", o->lasMinor, "LAS minor version to write: 2 or 4 (default: from content)")
      ->check(CLI::IsMember({2, 4}));
  cmd->add_option("--point-format", o->pointFormat, "LAS point data record format: 0-3 or 6-8 (default: from content)")
      ->check(CLI::IsMember({0, 1, 2, 3, 6, 7, 8}));
  cmd->add_option("--scale", o->scale, "LAS coordinate scale in metres (default: the input's, else 0.001)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--ply-ascii", o->plyAscii, "Write ASCII PLY instead of binary little endian");
  cmd->add_option("--ply-element", o->plyElement, "PLY element name (default: the input's, else vertex; Urb3DCD uses params)");
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      ProgressBar bar("convert");
      PointCloud cloud = readCloud(o->in, bar);
      WriteOptions w;
      if (o->lasMinor) w.lasMinorVersion = o->lasMinor;
      if (o->pointFormat >= 0) w.lasPointFormat = o->pointFormat;
      if (o->scale > 0) w.lasScale = std::array<double, 3>{o->scale, o->scale, o->scale};
      w.plyBinary = !o->plyAscii;
      w.plyElement = o->plyElement;
      writeCloud(cloud, o->out, w, bar);
      logInfo("wrote " + o->out + " (" + std::to_string(cloud.size()) + " points)");
    });
  });
}

}  // namespace dc3dcd::cli
