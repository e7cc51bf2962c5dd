// One epoch as VTK draws it: a vtkPolyData of vertices (float offsets from the pair's shared
// origin, so both epochs line up in one scene) with an RGBA point-data array (the mapper draws it
// as is: no per-update conversion copy), and its actor. Recolouring (colour mode) writes into that
// array and marks it modified — the geometry is built once. Highlighting a cluster rewrites only
// the colours of its points and of the cluster lit before (a per-group index of the drawn points),
// so a key press costs the size of two clusters, not of the cloud. Shared by the studio's views
// and `dc3dcd render`.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <vtkSmartPointer.h>

#include "cloud/point_cloud.h"
#include "render/point_colors.h"

class vtkActor;
class vtkPolyData;
class vtkUnsignedCharArray;
class vtkRenderer;
class vtkRenderPass;
class vtkRenderWindow;
class vtkScalarBarActor;
class vtkCamera;

namespace dc3dcd::render {

// Display decimation: above this many points a view draws an even subset (never drops points
// from labelling or export). Sized to the screen, not the cloud: a full-HD view has 2 M pixels,
// and on a software rasteriser (llvmpipe) a still frame of 6 M points took ~4 s per view.
inline constexpr std::size_t kDefaultDisplayBudget = 2'000'000;
// While the camera moves or right after a key, a view draws at most this many points (a preview
// sharing the same points and colours), then the full set once it settles. 50 k: on llvmpipe
// (2 cores) both views orbit at ~23 frames/s, at 100 k ~15 (bench_studio, 10 M points).
inline constexpr std::size_t kDefaultPreviewBudget = 50'000;

// Every `step`-th point when the cloud exceeds `budget`; empty: all points.
std::vector<std::uint32_t> decimationIndex(std::size_t count, std::size_t budget);
// The same even subset, plus for every group (cluster id >= 0) that it leaves with fewer than
// min(its size, `minPerGroup`) points, that many of its points (evenly spread over the group), so
// a small cluster is never missing from the display; sorted. Empty when count <= budget.
std::vector<std::uint32_t> representativeIndex(const std::vector<std::int32_t>& groupOfPoint, std::size_t budget,
                                               std::size_t minPerGroup = 64);

class PointScene {
 public:
  // `displayIndex`: the points drawn (empty: all).
  // `groupOfPoint` (per cloud point, optional): the preview keeps every group represented.
  explicit PointScene(const PointCloud& cloud, std::vector<std::uint32_t> displayIndex = {},
                      std::size_t previewBudget = kDefaultPreviewBudget,
                      const std::vector<std::int32_t>& groupOfPoint = {});
  ~PointScene();

  vtkActor* actor() const;
  // The preview actor (every k-th drawn point, same points and colour array); nullptr when the
  // scene is small enough to draw whole at interactive rates.
  vtkActor* previewActor() const;
  // Shows the preview instead of the full set (no-op without a preview).
  void setPreview(bool on);
  bool preview() const { return previewOn_; }
  vtkPolyData* polyData() const;
  const std::vector<std::uint32_t>& displayIndex() const { return displayIndex_; }
  std::size_t displayedCount() const { return count_; }
  // Index in the cloud of displayed point j.
  std::uint32_t cloudIndex(std::size_t j) const { return displayIndex_.empty() ? std::uint32_t(j) : displayIndex_[j]; }

  // 3 bytes per displayed point: the colours of the colour mode (kept; the current highlight is
  // drawn over them).
  void setColors(std::vector<std::uint8_t> rgb);
  // The group (cluster id; < 0: none) of every CLOUD point, for highlightGroup; empty: no groups.
  void setGroups(const std::vector<std::int32_t>& groupOfPoint);
  // Lights `group` and dims the other points by `dim` (applyHighlight's colours); nullopt: nothing
  // dimmed. Only the points of `group` and of the group lit before are rewritten.
  void highlightGroup(std::optional<std::int32_t> group, float dim = 0.8f);
  std::optional<std::int32_t> highlightedGroup() const { return lit_; }
  // Displayed points (indices j) of the highlighted group, increasing; empty when none.
  std::vector<std::uint32_t> highlightedPoints() const;
  // 1 per displayed point of the highlighted group; empty when none is highlighted.
  std::vector<std::uint8_t> highlightMask() const;
  // The RGB drawn for displayed point j (tests; the full set, not the preview).
  Rgb drawnColor(std::size_t j) const;
  // The preview's points: how many, which displayed point the k-th is, its colour (tests).
  std::size_t previewCount() const { return previewPick_.size(); }
  std::uint32_t previewDrawnIndex(std::size_t k) const { return previewPick_[k]; }
  Rgb previewColor(std::size_t k) const;
  void setPointSize(float size);
  // Bounds (in scene coordinates) of the displayed points with mask 1; false if none.
  bool maskBounds(const std::vector<std::uint8_t>& mask, double bounds[6]) const;

 private:
  vtkSmartPointer<vtkPolyData> poly_;
  vtkSmartPointer<vtkUnsignedCharArray> colors_;
  vtkSmartPointer<vtkActor> actor_;
  vtkSmartPointer<vtkPolyData> previewPoly_;
  vtkSmartPointer<vtkUnsignedCharArray> previewColors_;
  std::vector<std::uint32_t> previewPick_;
  vtkSmartPointer<vtkActor> previewActor_;
  bool previewOn_ = false;
  // Points of each group, sorted by group (CSR: the members of g are points[start[g]..start[g+1])),
  // as displayed indices for the full set and as preview indices for the preview.
  struct GroupIndex {
    std::vector<std::int32_t> ids;  // the groups present, increasing
    std::vector<std::uint32_t> start, points;
    std::size_t size(std::int32_t g) const;
    const std::uint32_t* begin(std::int32_t g) const;
  };
  GroupIndex groups_, previewGroups_;
  std::vector<std::uint8_t> base_;  // 3 bytes per displayed point
  std::optional<std::int32_t> lit_;
  float dim_ = 0.8f;
  void paintAll();
  void paintGroup(std::int32_t group, bool lit);
  std::vector<std::uint32_t> displayIndex_;
  std::size_t count_ = 0, cloudSize_ = 0;
};

// A legend for a colour scale: a scalar bar for continuous ramps, swatches with labels for
// categories (at most `maxEntries`); nullptr when there is nothing to show (RGB, cluster ids).
vtkSmartPointer<vtkScalarBarActor> makeLegend(const ColorScale& scale, std::size_t maxEntries = 16);

// Frames `bounds` (scene coordinates) from the camera's current direction, with a margin, so a
// small cluster fills the view and a large one fits; keeps the view-up. A degenerate box is
// grown to `minSize` metres.
void frameBounds(vtkCamera* camera, const double bounds[6], double minSize = 8.0);
// A readable default view of a box: from the south, looking down at ~50 degrees.
void setObliqueView(vtkCamera* camera, const double bounds[6]);

// Enables or disables eye-dome lighting on a renderer (vtkEDLShading render pass).
void setEyeDomeLighting(vtkRenderer* renderer, bool on);
// The eye-dome lighting pass, for a view that switches it on and off (keeps its buffers).
vtkSmartPointer<vtkRenderPass> makeEyeDomeLightingPass();

// Writes the window's current image as PNG (atomically: temporary file + rename). Throws Error.
void savePng(vtkRenderWindow* window, const std::string& path);

struct SnapshotOptions {
  int width = 1200, height = 900;
  ColorMode mode = ColorMode::Elevation;
  std::int64_t cluster = -1;      // >= 0: highlight this cluster, dim the rest, frame it
  float pointSize = 2.0f;
  bool eyeDomeLighting = false;
  bool legend = true;
  std::string title;              // drawn in the upper-left corner
  // Fixed camera (scene coordinates = offsets from the cloud's origin); unset: oblique view of
  // the cloud (or the cluster).
  bool fixedCamera = false;
  bool topView = false;           // straight down, north up (else oblique from the south)
  std::array<double, 3> position{0, 0, 0}, focalPoint{0, 0, 0}, viewUp{0, 0, 1};
  double viewAngle = 30.0;
};

// Offscreen snapshot of one cloud (`dc3dcd render`, report pictures, rendering tests). Needs an
// X server with Debian's VTK (xvfb-run). Throws Error on a bad option (no such cluster).
void renderSnapshot(const ColorInputs& inputs, const SnapshotOptions& options, const std::string& pngPath);

}  // namespace dc3dcd::render
