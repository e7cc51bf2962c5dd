#include "render/point_colors.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace dc3dcd::render {

namespace {

struct ModeInfo {
  ColorMode mode;
  const char* name;
  const char* label;
};
const ModeInfo kModes[] = {
    {ColorMode::Elevation, "elevation", "Elevation"},
    {ColorMode::Rgb, "rgb", "RGB"},
    {ColorMode::Intensity, "intensity", "Intensity"},
    {ColorMode::Classification, "classification", "Classification (ASPRS)"},
    {ColorMode::ClusterId, "cluster_id", "Cluster id"},
    {ColorMode::ChangeClass, "change_class", "Change class"},
    {ColorMode::HeightChange, "height_change", "Height change"},
    {ColorMode::RefinedClass, "refined_class", "Network class (refine, supervised)"},
};

std::uint8_t lerp8(std::uint8_t a, std::uint8_t b, double t) {
  return std::uint8_t(std::lround(a + (b - a) * t));
}

Rgb sampleRamp(const std::vector<Rgb>& stops, double t) {
  if (!(t >= 0)) t = 0;  // NaN too
  if (t > 1) t = 1;
  const double f = t * double(stops.size() - 1);
  const std::size_t i = std::min(stops.size() - 2, std::size_t(f));
  const double u = f - double(i);
  return {lerp8(stops[i][0], stops[i + 1][0], u), lerp8(stops[i][1], stops[i + 1][1], u),
          lerp8(stops[i][2], stops[i + 1][2], u)};
}

// A perceptually ordered ramp for elevation (dark blue - teal - green - yellow - light orange):
// readable both on dark backgrounds and when dimmed.
const std::vector<Rgb>& elevationStops() {
  static const std::vector<Rgb> s{{70, 60, 190}, {40, 120, 220}, {30, 180, 180}, {90, 205, 90},
                                  {230, 220, 60}, {250, 150, 60}, {245, 235, 220}};
  return s;
}
const std::vector<Rgb>& divergingStops() {
  static const std::vector<Rgb> s{{33, 82, 200}, {120, 165, 235}, {235, 235, 235}, {240, 140, 100}, {200, 30, 30}};
  return s;
}

std::size_t displayedCount(const ColorInputs& in) {
  return in.displayIndex && !in.displayIndex->empty() ? in.displayIndex->size() : in.cloud->size();
}
template <class F>
void forDisplayed(const ColorInputs& in, F&& f) {
  const std::size_t n = displayedCount(in);
  if (in.displayIndex && !in.displayIndex->empty()) {
    for (std::size_t j = 0; j < n; ++j) f(j, std::size_t((*in.displayIndex)[j]));
  } else {
    for (std::size_t j = 0; j < n; ++j) f(j, j);
  }
}

// The [lo, hi] percentiles of the finite values value(0..n-1), on a sample of at most ~200 k of
// them (every step-th): a 10 M-point cloud is never copied whole to rank it.
template <class Value>
std::pair<double, double> percentiles(std::size_t n, Value&& value, double lo, double hi) {
  std::vector<double> v;
  const std::size_t step = std::max<std::size_t>(1, n / 200000);
  for (std::size_t i = 0; i < n; i += step) {
    const double x = value(i);
    if (std::isfinite(x)) v.push_back(x);
  }
  if (v.empty()) return {0, 1};
  auto at = [&](double q) {
    const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + long(k), v.end());
    return v[k];
  };
  double a = at(lo), b = at(hi);
  if (!(b > a)) b = a + 1;
  return {a, b};
}

void fillRamp(ColorScale* scale, const std::vector<Rgb>& stops, double mn, double mx, const std::string& title) {
  if (!scale) return;
  scale->title = title;
  scale->categorical = false;
  scale->min = mn;
  scale->max = mx;
  scale->ramp.clear();
  for (int i = 0; i < 64; ++i) scale->ramp.push_back(sampleRamp(stops, i / 63.0));
}

}  // namespace

const char* colorModeName(ColorMode mode) {
  for (const auto& m : kModes)
    if (m.mode == mode) return m.name;
  return "elevation";
}
const char* colorModeLabel(ColorMode mode) {
  for (const auto& m : kModes)
    if (m.mode == mode) return m.label;
  return "Elevation";
}
std::optional<ColorMode> colorModeFromName(const std::string& name) {
  for (const auto& m : kModes)
    if (name == m.name) return m.mode;
  if (name == "cluster") return ColorMode::ClusterId;
  if (name == "class" || name == "change") return ColorMode::ChangeClass;
  if (name == "z" || name == "height") return ColorMode::Elevation;
  return std::nullopt;
}
const std::vector<ColorMode>& allColorModes() {
  static const std::vector<ColorMode> v = [] {
    std::vector<ColorMode> r;
    for (const auto& m : kModes) r.push_back(m.mode);
    return r;
  }();
  return v;
}

Rgb elevationRamp(double t) { return sampleRamp(elevationStops(), t); }
Rgb divergingRamp(double t) { return sampleRamp(divergingStops(), t); }

Rgb clusterColor(std::int64_t id) {
  if (id < 0) return {90, 90, 90};
  // Golden-ratio hues, alternating saturation/value so neighbours in id differ.
  const double h = std::fmod(double(id) * 0.6180339887498949 + 0.11, 1.0) * 6.0;
  const double s = (id % 3 == 0) ? 0.85 : (id % 3 == 1 ? 0.6 : 0.95);
  const double v = (id % 2 == 0) ? 0.95 : 0.78;
  const int i = int(h);
  const double f = h - i, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (i % 6) {
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
  }
  return {std::uint8_t(r * 255), std::uint8_t(g * 255), std::uint8_t(b * 255)};
}

Rgb asprsColor(int code) {
  switch (code) {
    case 0: case 1: return {170, 170, 170};   // never classified / unclassified
    case 2: return {166, 118, 64};            // ground
    case 3: return {150, 210, 120};           // low vegetation
    case 4: return {70, 170, 60};             // medium vegetation
    case 5: return {20, 110, 30};             // high vegetation
    case 6: return {220, 70, 60};             // building
    case 7: return {240, 60, 240};            // low point (noise)
    case 9: return {60, 120, 230};            // water
    case 10: return {120, 90, 60};            // rail
    case 11: return {80, 80, 80};             // road surface
    case 17: return {240, 200, 60};           // bridge deck
    case 18: return {255, 0, 255};            // high noise
    default: return clusterColor(code + 1000);
  }
}

const char* asprsName(int code) {
  switch (code) {
    case 0: return "Never classified";
    case 1: return "Unclassified";
    case 2: return "Ground";
    case 3: return "Low vegetation";
    case 4: return "Medium vegetation";
    case 5: return "High vegetation";
    case 6: return "Building";
    case 7: return "Low point (noise)";
    case 9: return "Water";
    case 10: return "Rail";
    case 11: return "Road surface";
    case 17: return "Bridge deck";
    case 18: return "High noise";
    default: return nullptr;
  }
}

Rgb defaultClassColor(int index) {
  static const Rgb palette[] = {
      {200, 200, 200},  // unchanged
      {230, 40, 40},    // new building
      {60, 120, 255},   // demolition
      {40, 200, 60},    // new vegetation
      {170, 240, 70},   // vegetation growth
      {170, 90, 30},    // missing vegetation
      {255, 210, 0},    // mobile objects
      {200, 60, 220}, {0, 200, 200}, {255, 130, 0},
  };
  const int n = int(sizeof palette / sizeof palette[0]);
  return index >= 0 && index < n ? palette[index] : clusterColor(index + 500);
}

namespace {
// Class codes per point (< 0: none) in the schema's colours, and their legend.
template <class Put>
void classColors(const ColorInputs& in, const std::vector<std::int32_t>& cls, const char* title, Put put, ColorScale* scale) {
  std::map<int, Rgb> colors;
  for (std::size_t k = 0; k < in.classes.size(); ++k) colors[in.classes[k].code] = in.classes[k].color;
  const Rgb unassigned{95, 95, 105};
  std::set<int> seen;
  forDisplayed(in, [&](std::size_t j, std::size_t i) {
    const int code = cls[i];
    seen.insert(code);
    auto it = colors.find(code);
    put(j, code < 0 ? unassigned : it != colors.end() ? it->second : defaultClassColor(code));
  });
  if (scale) {
    *scale = ColorScale{title, true, 0, 1, {}, {}};
    for (const ClassStyle& s : in.classes) scale->entries.push_back({s.name, s.color, double(s.code)});
    if (in.classes.empty())
      for (int code : seen)
        if (code >= 0) scale->entries.push_back({"class " + std::to_string(code), defaultClassColor(code), double(code)});
    if (seen.count(-1)) scale->entries.push_back({"Unassigned", unassigned, -1});
  }
}
}  // namespace

std::vector<ColorMode> availableModes(const ColorInputs& in) {
  std::vector<ColorMode> r{ColorMode::Elevation};
  if (!in.cloud) return r;
  const PointCloud& c = *in.cloud;
  if (c.has(attr::Red) && c.has(attr::Green) && c.has(attr::Blue)) r.push_back(ColorMode::Rgb);
  if (c.has(attr::Intensity)) r.push_back(ColorMode::Intensity);
  if (c.has(attr::Classification)) r.push_back(ColorMode::Classification);
  if ((in.clusterOfPoint && in.clusterOfPoint->size() == c.size()) || c.has(attr::ClusterId))
    r.push_back(ColorMode::ClusterId);
  if ((in.classOfPoint && in.classOfPoint->size() == c.size()) || c.has(attr::ChangeClass))
    r.push_back(ColorMode::ChangeClass);
  if (in.heightChange && in.heightChange->size() == c.size()) r.push_back(ColorMode::HeightChange);
  if (in.refinedClassOfPoint && in.refinedClassOfPoint->size() == c.size()) r.push_back(ColorMode::RefinedClass);
  return r;
}

std::vector<std::uint8_t> computeColors(ColorMode mode, const ColorInputs& in, ColorScale* scale) {
  std::vector<std::uint8_t> out;
  if (!in.cloud) return out;
  const PointCloud& c = *in.cloud;
  const std::size_t n = displayedCount(in);
  out.assign(3 * n, 0);
  auto put = [&](std::size_t j, Rgb rgb) {
    out[3 * j] = rgb[0];
    out[3 * j + 1] = rgb[1];
    out[3 * j + 2] = rgb[2];
  };
  const auto modes = availableModes(in);
  if (std::find(modes.begin(), modes.end(), mode) == modes.end()) mode = ColorMode::Elevation;

  switch (mode) {
    case ColorMode::Rgb: {
      const AttributeChannel &r = c.attribute(attr::Red), &g = c.attribute(attr::Green), &b = c.attribute(attr::Blue);
      double mx = 0;  // 8-bit or 16-bit colours
      for (std::size_t i = 0; i < c.size(); i += std::max<std::size_t>(1, c.size() / 10000))
        mx = std::max({mx, r.value(i), g.value(i), b.value(i)});
      const double k = mx > 255 ? 255.0 / 65535.0 : 1.0;
      forDisplayed(in, [&](std::size_t j, std::size_t i) {
        put(j, {std::uint8_t(std::clamp(r.value(i) * k, 0.0, 255.0)), std::uint8_t(std::clamp(g.value(i) * k, 0.0, 255.0)),
                std::uint8_t(std::clamp(b.value(i) * k, 0.0, 255.0))});
      });
      if (scale) *scale = ColorScale{"RGB", true, 0, 1, {}, {}};
      break;
    }
    case ColorMode::Intensity: {
      const AttributeChannel& a = c.attribute(attr::Intensity);
      const auto [lo, hi] = percentiles(c.size(), [&](std::size_t i) { return a.value(i); }, 0.02, 0.98);
      const std::vector<Rgb> grey{{25, 25, 25}, {240, 240, 240}};
      forDisplayed(in, [&](std::size_t j, std::size_t i) { put(j, sampleRamp(grey, (a.value(i) - lo) / (hi - lo))); });
      fillRamp(scale, grey, lo, hi, "Intensity");
      break;
    }
    case ColorMode::Classification: {
      const AttributeChannel& a = c.attribute(attr::Classification);
      std::set<int> seen;
      forDisplayed(in, [&](std::size_t j, std::size_t i) {
        const int code = int(a.value(i));
        seen.insert(code);
        put(j, asprsColor(code));
      });
      if (scale) {
        *scale = ColorScale{"Classification", true, 0, 1, {}, {}};
        for (int code : seen) {
          const char* nm = asprsName(code);
          scale->entries.push_back({std::to_string(code) + " " + (nm ? nm : "class"), asprsColor(code), double(code)});
        }
      }
      break;
    }
    case ColorMode::ClusterId: {
      std::vector<std::int32_t> fromAttr;
      const std::vector<std::int32_t>* ids = in.clusterOfPoint;
      if (!ids || ids->size() != c.size()) {
        const AttributeChannel& a = c.attribute(attr::ClusterId);
        fromAttr.resize(c.size());
        for (std::size_t i = 0; i < c.size(); ++i) {
          const double v = a.raw(i);
          fromAttr[i] = a.info().noData && v == *a.info().noData ? -1 : std::int32_t(a.value(i));
        }
        ids = &fromAttr;
      }
      forDisplayed(in, [&](std::size_t j, std::size_t i) { put(j, clusterColor((*ids)[i])); });
      if (scale) *scale = ColorScale{"Cluster id", true, 0, 1, {}, {}};  // too many for a legend
      break;
    }
    case ColorMode::ChangeClass: {
      std::vector<std::int32_t> fromAttr;
      const std::vector<std::int32_t>* cls = in.classOfPoint;
      if (!cls || cls->size() != c.size()) {
        const AttributeChannel& a = c.attribute(attr::ChangeClass);
        fromAttr.resize(c.size());
        for (std::size_t i = 0; i < c.size(); ++i) {
          const int v = int(a.value(i));
          fromAttr[i] = v == 255 ? -1 : v;
        }
        cls = &fromAttr;
      }
      classColors(in, *cls, "Change class", put, scale);
      break;
    }
    case ColorMode::RefinedClass:
      classColors(in, *in.refinedClassOfPoint, "Network class", put, scale);
      break;
    case ColorMode::HeightChange: {
      const std::vector<float>& dz = *in.heightChange;
      double r = percentiles(dz.size(), [&](std::size_t i) { return std::fabs(double(dz[i])); }, 0.0, 0.98).second;
      r = std::clamp(r, 1.0, 50.0);
      const Rgb noData{110, 110, 110};
      forDisplayed(in, [&](std::size_t j, std::size_t i) {
        put(j, std::isfinite(dz[i]) ? sampleRamp(divergingStops(), (dz[i] + r) / (2 * r)) : noData);
      });
      fillRamp(scale, divergingStops(), -r, r, "Height change (m)");
      break;
    }
    case ColorMode::Elevation:
    default: {
      const auto z = [&](std::size_t i) { return c.position(i).z(); };
      const auto [lo, hi] = percentiles(c.size(), z, 0.01, 0.99);
      forDisplayed(in, [&](std::size_t j, std::size_t i) { put(j, sampleRamp(elevationStops(), (z(i) - lo) / (hi - lo))); });
      fillRamp(scale, elevationStops(), lo, hi, "Elevation (m)");
      break;
    }
  }
  return out;
}

void litColor(const std::uint8_t* rgb, std::uint8_t* out) {
  // Lifted a little towards white: the cluster reads even where its colour is dark.
  for (int k = 0; k < 3; ++k) out[k] = std::uint8_t(255 - (255 - rgb[k]) * 3 / 4);
}

void dimmedColor(const std::uint8_t* rgb, float dim, std::uint8_t* out) {
  // Desaturated, then darkened towards the background: context, not content.
  const float keep = 1.0f - std::clamp(dim, 0.0f, 1.0f);
  const float grey = 60.0f * (1.0f - keep);
  const float l = 0.3f * rgb[0] + 0.59f * rgb[1] + 0.11f * rgb[2];
  for (int k = 0; k < 3; ++k) {
    const float desat = 0.3f * rgb[k] + 0.7f * l;
    out[k] = std::uint8_t(std::clamp(desat * keep + grey, 0.0f, 255.0f));
  }
}

void applyHighlight(const std::vector<std::uint8_t>& base, const std::vector<std::uint8_t>& mask, float dim,
                    std::vector<std::uint8_t>& out) {
  out.resize(base.size());
  const std::size_t n = base.size() / 3;
  if (mask.size() != n) {
    out = base;
    return;
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (mask[j])
      litColor(&base[3 * j], &out[3 * j]);
    else
      dimmedColor(&base[3 * j], dim, &out[3 * j]);
  }
}

}  // namespace dc3dcd::render
