// How the studio's views and `dc3dcd render` colour points: one RGB triple per point from a colour
// mode (elevation, RGB, intensity, classification, cluster id, change class, height change), plus
// the scale a legend draws. Plain C++ on core's PointCloud (no Qt, no VTK), so the same colours
// appear on screen, in snapshots and in tests. Highlighting a cluster dims the other points by a
// colour blend (an array update, never a geometry rebuild).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cloud/point_cloud.h"

namespace dc3dcd::render {

// RefinedClass: the network's own class per point after Refine from my names or a supervised
// training (what the network predicted, beside ChangeClass: the session's names as they stand).
enum class ColorMode { Elevation, Rgb, Intensity, Classification, ClusterId, ChangeClass, HeightChange, RefinedClass };

using Rgb = std::array<std::uint8_t, 3>;

// "elevation", "rgb", "intensity", "classification", "cluster_id", "change_class", "height_change",
// "refined_class".
const char* colorModeName(ColorMode mode);
// Human label: "Elevation", "Height change", ...
const char* colorModeLabel(ColorMode mode);
std::optional<ColorMode> colorModeFromName(const std::string& name);
const std::vector<ColorMode>& allColorModes();

// One categorical legend entry, or the two ends of a continuous ramp.
struct LegendEntry {
  std::string label;
  Rgb color;
  double value = 0;  // the category's value (class code, cluster id)
};

struct ColorScale {
  std::string title;
  bool categorical = false;
  double min = 0, max = 1;                 // continuous: the clipped range
  std::vector<Rgb> ramp;                   // continuous: evenly spaced ramp colours
  std::vector<LegendEntry> entries;        // categorical
};

// A change class as the views draw it (from the schema: code, name, colour).
struct ClassStyle {
  int code = 0;
  std::string name;
  Rgb color{128, 128, 128};
};

// What a colour mode may need besides the cloud. Pointers may be null when the mode doesn't use
// them; a mode whose data is absent falls back to elevation (availableModes() says which exist).
struct ColorInputs {
  const PointCloud* cloud = nullptr;
  const std::vector<std::int32_t>* clusterOfPoint = nullptr;  // per point; < 0: none
  const std::vector<std::int32_t>* classOfPoint = nullptr;    // per point change class code; < 0: unassigned
  const std::vector<std::int32_t>* refinedClassOfPoint = nullptr;  // per point, refine's class code; < 0: none
  const std::vector<float>* heightChange = nullptr;           // per point, m; NaN: no data
  std::vector<ClassStyle> classes;                            // for ChangeClass, RefinedClass
  // Only these points (display decimation); empty: all points.
  const std::vector<std::uint32_t>* displayIndex = nullptr;
};

// Modes that have data for these inputs (elevation always).
std::vector<ColorMode> availableModes(const ColorInputs& in);

// 3 bytes per displayed point. `scale` (optional) receives what a legend shows.
std::vector<std::uint8_t> computeColors(ColorMode mode, const ColorInputs& in, ColorScale* scale = nullptr);

// Writes into `out` (3 bytes per displayed point) `base` with the points where `mask` is 0
// blended towards a dark grey (`dim` in [0, 1]: 1 = fully grey) — the current cluster stands out,
// the rest stays readable as context. mask empty: nothing dimmed.
void applyHighlight(const std::vector<std::uint8_t>& base, const std::vector<std::uint8_t>& mask,
                    float dim, std::vector<std::uint8_t>& out);
// applyHighlight's two colours of one point (3 bytes `rgb` to 3 bytes `out`): a point of the
// highlighted cluster, lifted towards white; a context point, desaturated and darkened by `dim`.
void litColor(const std::uint8_t* rgb, std::uint8_t* out);
void dimmedColor(const std::uint8_t* rgb, float dim, std::uint8_t* out);

// Colours of a categorical palette: cluster ids (hashed hues), ASPRS classification codes.
Rgb clusterColor(std::int64_t id);
Rgb asprsColor(int code);
const char* asprsName(int code);
// The default colour of a change class by its index in a schema (Urb3DCD's order: unchanged grey,
// new building red, demolition ..., mobile objects yellow).
Rgb defaultClassColor(int index);
// Continuous ramps sampled at t in [0, 1].
Rgb elevationRamp(double t);
Rgb divergingRamp(double t);  // blue - white - red

}  // namespace dc3dcd::render
