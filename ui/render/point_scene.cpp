#include "render/point_scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkEDLShading.h>
#include <vtkFloatArray.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkOpenGLRenderer.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderStepsPass.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkTypeInt32Array.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVariant.h>
#include <vtkWindowToImageFilter.h>

#include "common/error.h"

namespace dc3dcd::render {

std::vector<std::uint32_t> decimationIndex(std::size_t count, std::size_t budget) {
  std::vector<std::uint32_t> idx;
  if (budget == 0 || count <= budget) return idx;
  const double step = double(count) / double(budget);
  idx.reserve(budget);
  for (std::size_t j = 0; j < budget; ++j) idx.push_back(std::uint32_t(std::min<double>(double(count - 1), std::floor(j * step))));
  return idx;
}

std::vector<std::uint32_t> representativeIndex(const std::vector<std::int32_t>& groupOfPoint, std::size_t budget,
                                               std::size_t minPerGroup) {
  std::vector<std::uint32_t> idx = decimationIndex(groupOfPoint.size(), budget);
  if (idx.empty()) return idx;
  std::int32_t maxId = -1;
  for (std::int32_t g : groupOfPoint) maxId = std::max(maxId, g);
  if (maxId < 0) return idx;
  std::vector<std::size_t> size(std::size_t(maxId) + 1, 0), picked(size.size(), 0);
  for (std::int32_t g : groupOfPoint)
    if (g >= 0) ++size[std::size_t(g)];
  for (std::uint32_t i : idx)
    if (groupOfPoint[i] >= 0) ++picked[std::size_t(groupOfPoint[i])];
  // Per short group: take every stride-th of its points (a running count per group).
  std::vector<double> stride(size.size(), 0.0), next(size.size(), 0.0);
  std::vector<std::size_t> seen(size.size(), 0);
  bool any = false;
  for (std::size_t g = 0; g < size.size(); ++g) {
    const std::size_t want = std::min(size[g], minPerGroup);
    if (size[g] > 0 && picked[g] < want) {
      stride[g] = double(size[g]) / double(want);
      any = true;
    }
  }
  if (!any) return idx;
  for (std::size_t i = 0; i < groupOfPoint.size(); ++i) {
    const std::int32_t g = groupOfPoint[i];
    if (g < 0 || stride[std::size_t(g)] == 0.0) continue;
    const std::size_t k = seen[std::size_t(g)]++;
    if (double(k) >= next[std::size_t(g)]) {
      idx.push_back(std::uint32_t(i));
      next[std::size_t(g)] += stride[std::size_t(g)];
    }
  }
  std::sort(idx.begin(), idx.end());
  idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
  return idx;
}

PointScene::PointScene(const PointCloud& cloud, std::vector<std::uint32_t> displayIndex, std::size_t previewBudget,
                       const std::vector<std::int32_t>& groupOfPoint)
    : displayIndex_(std::move(displayIndex)) {
  count_ = displayIndex_.empty() ? cloud.size() : displayIndex_.size();
  cloudSize_ = cloud.size();
  vtkNew<vtkFloatArray> xyz;
  xyz->SetNumberOfComponents(3);
  xyz->SetNumberOfTuples(vtkIdType(count_));
  float* dst = xyz->GetPointer(0);
  const float* src = cloud.positions();
  for (std::size_t j = 0; j < count_; ++j) {
    const std::size_t i = cloudIndex(j);
    dst[3 * j] = src[3 * i];
    dst[3 * j + 1] = src[3 * i + 1];
    dst[3 * j + 2] = src[3 * i + 2];
  }
  vtkNew<vtkPoints> points;
  points->SetData(xyz);

  // One poly-vertex cell holding every point, in 32-bit storage (4 bytes per point, not 16).
  vtkNew<vtkTypeInt32Array> offsets, connectivity;
  offsets->SetNumberOfValues(2);
  offsets->SetValue(0, 0);
  offsets->SetValue(1, std::int32_t(count_));
  connectivity->SetNumberOfValues(vtkIdType(count_));
  std::int32_t* c = connectivity->GetPointer(0);
  for (std::size_t j = 0; j < count_; ++j) c[j] = std::int32_t(j);
  vtkNew<vtkCellArray> verts;
  verts->SetData(offsets, connectivity);

  poly_ = vtkSmartPointer<vtkPolyData>::New();
  poly_->SetPoints(points);
  if (count_ > 0) poly_->SetVerts(verts);
  colors_ = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors_->SetName("colors");
  colors_->SetNumberOfComponents(4);
  colors_->SetNumberOfTuples(vtkIdType(count_));
  colors_->Fill(200);
  for (std::size_t j = 0; j < count_; ++j) colors_->GetPointer(0)[4 * j + 3] = 255;
  poly_->GetPointData()->SetScalars(colors_);

  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(poly_);
  mapper->SetColorModeToDirectScalars();
  mapper->ScalarVisibilityOn();
  mapper->SetScalarModeToUsePointData();
  actor_ = vtkSmartPointer<vtkActor>::New();
  actor_->SetMapper(mapper);
  actor_->GetProperty()->SetPointSize(2.0f);
  actor_->GetProperty()->SetRepresentationToPoints();
  actor_->GetProperty()->LightingOff();

  if (previewBudget > 0 && count_ > previewBudget) {
    // Its own small copy of every k-th drawn point and of their colours: a colour update uploads
    // only those to the GPU while the full set waits hidden.
    if (groupOfPoint.size() == cloud.size()) {
      std::vector<std::int32_t> groupOfDrawn(count_);
      for (std::size_t j = 0; j < count_; ++j) groupOfDrawn[j] = groupOfPoint[cloudIndex(j)];
      previewPick_ = representativeIndex(groupOfDrawn, previewBudget, 16);
    } else {
      previewPick_ = decimationIndex(count_, previewBudget);
    }
    const std::size_t m = previewPick_.size();
    vtkNew<vtkFloatArray> pxyz;
    pxyz->SetNumberOfComponents(3);
    pxyz->SetNumberOfTuples(vtkIdType(m));
    float* pd = pxyz->GetPointer(0);
    for (std::size_t j = 0; j < m; ++j)
      for (int k = 0; k < 3; ++k) pd[3 * j + k] = dst[3 * std::size_t(previewPick_[j]) + k];
    vtkNew<vtkPoints> ppoints;
    ppoints->SetData(pxyz);
    vtkNew<vtkTypeInt32Array> pOffsets, pConnectivity;
    pOffsets->SetNumberOfValues(2);
    pOffsets->SetValue(0, 0);
    pOffsets->SetValue(1, std::int32_t(m));
    pConnectivity->SetNumberOfValues(vtkIdType(m));
    for (std::size_t j = 0; j < m; ++j) pConnectivity->SetValue(vtkIdType(j), std::int32_t(j));
    vtkNew<vtkCellArray> pVerts;
    pVerts->SetData(pOffsets, pConnectivity);
    previewColors_ = vtkSmartPointer<vtkUnsignedCharArray>::New();
    previewColors_->SetName("colors");
    previewColors_->SetNumberOfComponents(4);
    previewColors_->SetNumberOfTuples(vtkIdType(m));
    previewColors_->Fill(200);
    for (std::size_t j = 0; j < m; ++j) previewColors_->GetPointer(0)[4 * j + 3] = 255;
    previewPoly_ = vtkSmartPointer<vtkPolyData>::New();
    previewPoly_->SetPoints(ppoints);
    previewPoly_->SetVerts(pVerts);
    previewPoly_->GetPointData()->SetScalars(previewColors_);
    vtkNew<vtkPolyDataMapper> pMapper;
    pMapper->SetInputData(previewPoly_);
    pMapper->SetColorModeToDirectScalars();
    pMapper->ScalarVisibilityOn();
    pMapper->SetScalarModeToUsePointData();
    previewActor_ = vtkSmartPointer<vtkActor>::New();
    previewActor_->SetMapper(pMapper);
    previewActor_->GetProperty()->SetPointSize(3.0f);
    previewActor_->GetProperty()->SetRepresentationToPoints();
    previewActor_->GetProperty()->LightingOff();
    previewActor_->VisibilityOff();
  }
}

vtkActor* PointScene::previewActor() const { return previewActor_; }

void PointScene::setPreview(bool on) {
  if (!previewActor_) return;
  previewOn_ = on;
  previewActor_->SetVisibility(on);
  actor_->SetVisibility(!on);
}

PointScene::~PointScene() = default;

vtkActor* PointScene::actor() const { return actor_; }
vtkPolyData* PointScene::polyData() const { return poly_; }

std::size_t PointScene::GroupIndex::size(std::int32_t g) const {
  const auto it = std::lower_bound(ids.begin(), ids.end(), g);
  if (it == ids.end() || *it != g) return 0;
  const std::size_t r = std::size_t(it - ids.begin());
  return start[r + 1] - start[r];
}

const std::uint32_t* PointScene::GroupIndex::begin(std::int32_t g) const {
  const auto it = std::lower_bound(ids.begin(), ids.end(), g);
  return it == ids.end() || *it != g ? nullptr : points.data() + start[std::size_t(it - ids.begin())];
}

namespace {

// The points (0..n-1) of each group id present, in point order per group; `groupOf(k)` < 0: none.
template <class GroupOf>
void buildGroupIndex(std::size_t n, GroupOf&& groupOf, std::vector<std::int32_t>& ids,
                     std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& points) {
  ids.clear();
  for (std::size_t k = 0; k < n; ++k)
    if (groupOf(k) >= 0 && (ids.empty() || ids.back() != groupOf(k))) ids.push_back(groupOf(k));
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  auto rowOf = [&](std::int32_t g) { return std::size_t(std::lower_bound(ids.begin(), ids.end(), g) - ids.begin()); };
  start.assign(ids.size() + 1, 0);
  std::vector<std::uint32_t> row(n, std::uint32_t(-1));
  for (std::size_t k = 0; k < n; ++k)
    if (groupOf(k) >= 0) ++start[(row[k] = std::uint32_t(rowOf(groupOf(k)))) + 1];
  for (std::size_t r = 0; r < ids.size(); ++r) start[r + 1] += start[r];
  points.resize(start.back());
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < n; ++k)
    if (row[k] != std::uint32_t(-1)) points[fill[row[k]]++] = std::uint32_t(k);
}

}  // namespace

void PointScene::setGroups(const std::vector<std::int32_t>& groupOfPoint) {
  groups_ = {};
  previewGroups_ = {};
  if (groupOfPoint.size() == cloudSize_ && cloudSize_ > 0) {
    buildGroupIndex(count_, [&](std::size_t j) { return groupOfPoint[cloudIndex(j)]; }, groups_.ids, groups_.start,
                    groups_.points);
    buildGroupIndex(previewPick_.size(), [&](std::size_t k) { return groupOfPoint[cloudIndex(previewPick_[k])]; },
                    previewGroups_.ids, previewGroups_.start, previewGroups_.points);
  }
  if (lit_) paintAll();  // the lit points are those of the new groups
}

void PointScene::setColors(std::vector<std::uint8_t> rgb) {
  if (rgb.size() != 3 * count_) return;
  base_ = std::move(rgb);
  paintAll();
}

void PointScene::highlightGroup(std::optional<std::int32_t> group, float dim) {
  if (group == lit_ && dim == dim_) return;
  if (!group || !lit_ || dim != dim_) {  // every point changes: dimmed <-> not dimmed
    lit_ = group;
    dim_ = dim;
    paintAll();
    return;
  }
  const std::int32_t before = *lit_;
  lit_ = group;
  paintGroup(before, false);
  paintGroup(*group, true);
}

void PointScene::paintAll() {
  if (base_.size() != 3 * count_) return;
  const std::uint8_t* b = base_.data();
  unsigned char* c = colors_->GetPointer(0);
  for (std::size_t j = 0; j < count_; ++j) {
    if (lit_)
      dimmedColor(b + 3 * j, dim_, c + 4 * j);
    else
      std::copy(b + 3 * j, b + 3 * j + 3, c + 4 * j);
  }
  if (previewPoly_) {
    unsigned char* p = previewColors_->GetPointer(0);
    for (std::size_t k = 0; k < previewPick_.size(); ++k) std::copy(c + 4 * std::size_t(previewPick_[k]), c + 4 * std::size_t(previewPick_[k]) + 3, p + 4 * k);
  }
  if (lit_) paintGroup(*lit_, true);
  colors_->Modified();
  poly_->Modified();
  if (previewPoly_) {
    previewColors_->Modified();
    previewPoly_->Modified();
  }
}

void PointScene::paintGroup(std::int32_t group, bool lit) {
  if (base_.size() != 3 * count_) return;
  const std::uint8_t* b = base_.data();
  auto paint = [&](std::size_t j, unsigned char* out) {
    if (lit)
      litColor(b + 3 * j, out);
    else
      dimmedColor(b + 3 * j, dim_, out);
  };
  unsigned char* c = colors_->GetPointer(0);
  const std::uint32_t* m = groups_.begin(group);
  for (std::size_t k = 0, n = groups_.size(group); k < n; ++k) paint(m[k], c + 4 * std::size_t(m[k]));
  colors_->Modified();
  if (previewPoly_) {
    unsigned char* p = previewColors_->GetPointer(0);
    const std::uint32_t* pm = previewGroups_.begin(group);
    for (std::size_t k = 0, n = previewGroups_.size(group); k < n; ++k)
      paint(previewPick_[pm[k]], p + 4 * std::size_t(pm[k]));
    previewColors_->Modified();
  }
}

std::vector<std::uint32_t> PointScene::highlightedPoints() const {
  if (!lit_) return {};
  const std::uint32_t* m = groups_.begin(*lit_);
  return m ? std::vector<std::uint32_t>(m, m + groups_.size(*lit_)) : std::vector<std::uint32_t>{};
}

std::vector<std::uint8_t> PointScene::highlightMask() const {
  if (!lit_) return {};
  std::vector<std::uint8_t> mask(count_, 0);
  for (std::uint32_t j : highlightedPoints()) mask[j] = 1;
  return mask;
}

Rgb PointScene::drawnColor(std::size_t j) const {
  const unsigned char* c = colors_->GetPointer(0) + 4 * j;
  return {c[0], c[1], c[2]};
}

Rgb PointScene::previewColor(std::size_t k) const {
  const unsigned char* c = previewColors_->GetPointer(0) + 4 * k;
  return {c[0], c[1], c[2]};
}

void PointScene::setPointSize(float size) {
  actor_->GetProperty()->SetPointSize(size);
  // Same size: a software rasteriser (llvmpipe) pays per fragment, and the preview is for speed.
  if (previewActor_) previewActor_->GetProperty()->SetPointSize(size);
}

bool PointScene::maskBounds(const std::vector<std::uint8_t>& mask, double b[6]) const {
  if (mask.size() != count_) return false;
  const float* p = static_cast<vtkFloatArray*>(poly_->GetPoints()->GetData())->GetPointer(0);
  b[0] = b[2] = b[4] = 1e300;
  b[1] = b[3] = b[5] = -1e300;
  bool any = false;
  for (std::size_t j = 0; j < count_; ++j) {
    if (!mask[j]) continue;
    any = true;
    for (int k = 0; k < 3; ++k) {
      b[2 * k] = std::min(b[2 * k], double(p[3 * j + k]));
      b[2 * k + 1] = std::max(b[2 * k + 1], double(p[3 * j + k]));
    }
  }
  return any;
}

vtkSmartPointer<vtkScalarBarActor> makeLegend(const ColorScale& scale, std::size_t maxEntries) {
  if (scale.categorical && scale.entries.empty()) return nullptr;
  if (!scale.categorical && scale.ramp.size() < 2) return nullptr;
  vtkNew<vtkLookupTable> lut;
  auto bar = vtkSmartPointer<vtkScalarBarActor>::New();
  if (scale.categorical) {
    const std::size_t n = std::min(maxEntries, scale.entries.size());
    lut->SetNumberOfTableValues(vtkIdType(n));
    lut->IndexedLookupOn();
    for (std::size_t i = 0; i < n; ++i) {
      const auto& e = scale.entries[i];
      lut->SetTableValue(vtkIdType(i), e.color[0] / 255.0, e.color[1] / 255.0, e.color[2] / 255.0, 1.0);
      lut->SetAnnotation(vtkVariant(e.value), e.label);
    }
    bar->SetDrawAnnotations(true);
    bar->SetMaximumWidthInPixels(260);
  } else {
    lut->SetNumberOfTableValues(vtkIdType(scale.ramp.size()));
    for (std::size_t i = 0; i < scale.ramp.size(); ++i)
      lut->SetTableValue(vtkIdType(i), scale.ramp[i][0] / 255.0, scale.ramp[i][1] / 255.0, scale.ramp[i][2] / 255.0, 1.0);
    lut->SetRange(scale.min, scale.max);
    bar->SetNumberOfLabels(5);
    bar->SetPosition(0.855, 0.08);  // continuous ramps on the right, categories on the left
    bar->SetLabelFormat("%-#6.1f");
    bar->SetMaximumWidthInPixels(110);
  }
  lut->Build();
  bar->SetLookupTable(lut);
  bar->SetTitle(scale.title.c_str());
  if (scale.categorical) bar->SetPosition(0.05, 0.08);
  bar->SetWidth(0.11);
  bar->SetHeight(0.4);
  bar->SetMaximumHeightInPixels(320);
  bar->GetTitleTextProperty()->SetFontSize(14);
  bar->GetTitleTextProperty()->SetBold(true);
  bar->GetLabelTextProperty()->SetFontSize(12);
  bar->GetAnnotationTextProperty()->SetFontSize(12);
  bar->SetUnconstrainedFontSize(true);
  bar->SetTextPositionToPrecedeScalarBar();
  return bar;
}

void frameBounds(vtkCamera* camera, const double b[6], double minSize) {
  double c[3], sq = 0;
  for (int k = 0; k < 3; ++k) {
    c[k] = 0.5 * (b[2 * k] + b[2 * k + 1]);
    sq += 0.25 * (b[2 * k + 1] - b[2 * k]) * (b[2 * k + 1] - b[2 * k]);
  }
  const double radius = std::max(0.8 * std::sqrt(sq), 0.5 * minSize);
  double pos[3], fp[3];
  camera->GetPosition(pos);
  camera->GetFocalPoint(fp);
  double d[3] = {pos[0] - fp[0], pos[1] - fp[1], pos[2] - fp[2]};
  double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (!(len > 0)) {
    d[0] = 0; d[1] = -1; d[2] = 1;
    len = std::sqrt(2.0);
  }
  const double angle = camera->GetViewAngle() * M_PI / 180.0;
  const double dist = 1.15 * radius / std::sin(0.5 * angle);
  camera->SetFocalPoint(c);
  camera->SetPosition(c[0] + d[0] / len * dist, c[1] + d[1] / len * dist, c[2] + d[2] / len * dist);
}

void setObliqueView(vtkCamera* camera, const double b[6]) {
  const double c[3] = {0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5])};
  camera->SetFocalPoint(c);
  camera->SetPosition(c[0], c[1] - 1.0, c[2] + 1.2);  // from the south, ~50 degrees down
  camera->SetViewUp(0, 0, 1);
  camera->OrthogonalizeViewUp();
  frameBounds(camera, b);
}

vtkSmartPointer<vtkRenderPass> makeEyeDomeLightingPass() {
  vtkNew<vtkRenderStepsPass> steps;
  auto edl = vtkSmartPointer<vtkEDLShading>::New();
  edl->SetDelegatePass(steps);
  return edl;
}

void setEyeDomeLighting(vtkRenderer* renderer, bool on) {
  auto* gl = vtkOpenGLRenderer::SafeDownCast(renderer);
  if (!gl) return;
  gl->SetPass(on ? makeEyeDomeLightingPass() : nullptr);
}

void savePng(vtkRenderWindow* window, const std::string& path) {
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  const std::string tmp = path + ".tmp.png";
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(tmp.c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  if (writer->GetErrorCode() != 0) {
    std::remove(tmp.c_str());
    throwFileError(path, "cannot write PNG");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throwFileError(path, "cannot rename the PNG into place");
  }
}

void renderSnapshot(const ColorInputs& inputs, const SnapshotOptions& o, const std::string& pngPath) {
  if (!inputs.cloud || inputs.cloud->empty()) throw Error("render: the cloud has no points");
  const PointCloud& cloud = *inputs.cloud;
  PointScene scene(cloud, inputs.displayIndex ? *inputs.displayIndex : std::vector<std::uint32_t>{});
  ColorScale scale;
  std::vector<std::uint8_t> colors = computeColors(o.mode, inputs, &scale);

  std::vector<std::uint8_t> mask;
  scene.setColors(std::move(colors));
  if (o.cluster >= 0) {
    std::vector<std::int32_t> fromAttr;
    const std::vector<std::int32_t>* ids = inputs.clusterOfPoint;
    if (!ids || ids->size() != cloud.size()) {
      if (!cloud.has(attr::ClusterId)) throw Error("render: --cluster needs a cloud with a cluster_id attribute");
      const AttributeChannel& a = cloud.attribute(attr::ClusterId);
      fromAttr.resize(cloud.size());
      for (std::size_t i = 0; i < cloud.size(); ++i) fromAttr[i] = std::int32_t(a.value(i));
      ids = &fromAttr;
    }
    if (o.cluster > std::numeric_limits<std::int32_t>::max())
      throw Error("render: cluster " + std::to_string(o.cluster) + " has no points");
    scene.setGroups(*ids);
    scene.highlightGroup(std::int32_t(o.cluster), 0.75f);
    mask = scene.highlightMask();
    if (scene.highlightedPoints().empty()) throw Error("render: cluster " + std::to_string(o.cluster) + " has no points");
  }
  scene.setPointSize(o.pointSize);

  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(0.09, 0.10, 0.12);
  renderer->SetBackground2(0.20, 0.22, 0.26);
  renderer->GradientBackgroundOn();
  renderer->AddActor(scene.actor());
  // Texts and legend on a layer above the points, outside the eye-dome-lighting pass.
  vtkNew<vtkRenderer> overlay;
  overlay->SetLayer(1);
  overlay->InteractiveOff();
  if (o.legend)
    if (auto legend = makeLegend(scale)) overlay->AddActor2D(legend);
  if (!o.title.empty()) {
    vtkNew<vtkTextActor> title;
    title->SetInput(o.title.c_str());
    title->GetTextProperty()->SetFontSize(18);
    title->GetTextProperty()->SetColor(0.95, 0.95, 0.95);
    title->SetDisplayPosition(12, o.height - 32);
    overlay->AddActor2D(title);
  }
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetSize(o.width, o.height);
  window->SetMultiSamples(0);
  window->SetNumberOfLayers(2);
  window->AddRenderer(renderer);
  window->AddRenderer(overlay);
  setEyeDomeLighting(renderer, o.eyeDomeLighting);

  vtkCamera* cam = renderer->GetActiveCamera();
  if (o.fixedCamera) {
    cam->SetPosition(o.position.data());
    cam->SetFocalPoint(o.focalPoint.data());
    cam->SetViewUp(o.viewUp.data());
    cam->SetViewAngle(o.viewAngle);
  } else {
    double b[6];
    scene.polyData()->GetBounds(b);
    setObliqueView(cam, b);
    if (o.topView) {
      const double c[3] = {0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5])};
      cam->SetFocalPoint(c);
      cam->SetPosition(c[0], c[1], c[2] + 1.0);
      cam->SetViewUp(0, 1, 0);
      frameBounds(cam, b);
    }
    if (!mask.empty() && scene.maskBounds(mask, b)) frameBounds(cam, b);
  }
  renderer->ResetCameraClippingRange();
  window->Render();
  savePng(window, pngPath);
}

}  // namespace dc3dcd::render
