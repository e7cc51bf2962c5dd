// dc3dcd render CLOUD --color MODE [--cluster ID] -o PNG: an offscreen VTK snapshot of a cloud, a
// cluster in it, or a change map — the same drawing code as the studio's views (ui/render). VTK
// draws through X on Debian: run it under `xvfb-run -a` on a machine without a display. Built into
// dc3dcd-render.so (render_module.cpp); without the UI (-DDC3DCD_BUILD_UI=OFF) there is no such
// module and the subcommand says so (exit 1, command_modules.cpp).
#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "cli_support.h"

#include <vtkObject.h>

#include "eval/class_schema.h"
#include "io/cloud_io.h"
#include "render/point_colors.h"
#include "render/point_scene.h"
#include "workflow/epoch_files.h"

namespace dc3dcd::cli {

void registerRender(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", moduleCommandDescription("render"));
  struct Opts {
    std::string cloud, out, color = "elevation", clusters, schema = "urb3dcd", title, view = "oblique";
    long long cluster = -1;
    int width = 1200, height = 900;
    float pointSize = 2.0f;
    bool edl = false, noLegend = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("cloud", o->cloud, "A point cloud (LAS, PLY, XYZ)")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", o->out, "The PNG to write")->required();
  cmd->add_option("--color", o->color,
                  "elevation | rgb | intensity | classification | cluster_id | change_class")->capture_default_str();
  cmd->add_option("--cluster", o->cluster, "Highlight this cluster (dim the rest) and frame it");
  cmd->add_option("--clusters", o->clusters, "Cluster ids from this file (a text column or a cloud) instead of the cloud's cluster_id");
  cmd->add_option("--schema", o->schema, "Class names and colours for change_class: urb3dcd, ahn or a JSON file")->capture_default_str();
  cmd->add_option("--view", o->view, "oblique (from the south, ~50 degrees down) or top")
      ->check(CLI::IsMember({"oblique", "top"}))->capture_default_str();
  cmd->add_option("--width", o->width, "Image width, pixels")->capture_default_str()->check(CLI::Range(16, 8192));
  cmd->add_option("--height", o->height, "Image height, pixels")->capture_default_str()->check(CLI::Range(16, 8192));
  cmd->add_option("--point-size", o->pointSize, "Point size, pixels")->capture_default_str()->check(CLI::Range(1.0, 20.0));
  cmd->add_flag("--edl", o->edl, "Eye-dome lighting");
  cmd->add_flag("--no-legend", o->noLegend, "No legend");
  cmd->add_option("--title", o->title, "Text in the upper-left corner");
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      const auto mode = render::colorModeFromName(o->color);
      if (!mode) throw UsageError("render: unknown --color '" + o->color + "' (elevation, rgb, intensity, classification, cluster_id, change_class)");
      if (*mode == render::ColorMode::HeightChange)
        throw UsageError("render: height_change compares two epochs: use the studio, or render a cloud that carries a change attribute");
      const char* display = std::getenv("DISPLAY");
      if (!display || !*display)
        throw Error("render: no X display (Debian's VTK draws through X): run it as `xvfb-run -a dc3dcd render ...`");
      vtkObject::GlobalWarningDisplayOff();
      const ClassSchema schema = ClassSchema::load(o->schema);
      ProgressBar bar("render");
      PointCloud cloud = readCloud(o->cloud, bar);
      std::vector<std::int32_t> ids;
      render::ColorInputs in;
      in.cloud = &cloud;
      if (!o->clusters.empty()) {
        ids = readPerPointValues(o->clusters, attr::ClusterId);
        if (ids.size() != cloud.size())
          throwFileError(o->clusters, std::to_string(ids.size()) + " cluster ids for the " + std::to_string(cloud.size()) +
                                          " points of " + o->cloud);
        in.clusterOfPoint = &ids;
      }
      for (int c = 0; c < schema.size(); ++c) {
        const std::string hex = schema.colour(c);
        const unsigned v = unsigned(std::strtoul(hex.c_str() + 1, nullptr, 16));
        in.classes.push_back({schema.ids[std::size_t(c)], schema.names[std::size_t(c)],
                              {std::uint8_t(v >> 16), std::uint8_t(v >> 8), std::uint8_t(v)}});
      }
      const auto available = render::availableModes(in);
      if (std::find(available.begin(), available.end(), *mode) == available.end())
        throwFileError(o->cloud, std::string("no data for --color ") + render::colorModeName(*mode) +
                                     (*mode == render::ColorMode::ClusterId ? " (no cluster_id: give --clusters FILE)" : ""));
      const std::vector<std::uint32_t> display2 = render::decimationIndex(cloud.size(), render::kDefaultDisplayBudget);
      in.displayIndex = &display2;
      render::SnapshotOptions so;
      so.width = o->width;
      so.height = o->height;
      so.mode = *mode;
      so.cluster = o->cluster;
      so.pointSize = o->pointSize;
      so.eyeDomeLighting = o->edl;
      so.legend = !o->noLegend;
      so.title = o->title;
      so.topView = o->view == "top";
      render::renderSnapshot(in, so, o->out);
      if (!globals().quiet) std::printf("wrote %s (%dx%d, %s)\n", o->out.c_str(), o->width, o->height, render::colorModeName(*mode));
    });
  });
}

}  // namespace dc3dcd::cli
