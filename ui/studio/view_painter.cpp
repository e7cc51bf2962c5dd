#include "studio/view_painter.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QStandardItemModel>
#include <QTimer>
#include <QToolBar>

#include <vtkCamera.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkRenderer.h>

#include <algorithm>

#include "studio/studio_parts.h"
#include "views/cloud_view.h"

namespace dc3dcd::ui {

ViewPainter::ViewPainter(StudioDocument& doc, StudioCommands& commands, CloudView* view1, CloudView* view2,
                         QObject* parent)
    : QObject(parent), doc_(doc), commands_(commands), view1_(view1), view2_(view2) {
  // Big clouds: both views draw their previews while the mouse moves the shared camera.
  for (CloudView* v : {view1_, view2_}) {
    connect(v, &CloudView::interactionStarted, this, [this] { setPreview(true); });
    connect(v, &CloudView::interactionEnded, this, [this] {
      setPreview(false);
      render();
    });
  }
  settleTimer_ = new QTimer(this);
  settleTimer_->setSingleShot(true);
  settleTimer_->setInterval(300);
  connect(settleTimer_, &QTimer::timeout, this, [this] {
    setPreview(false);
    render();
  });
}

void ViewPainter::addControls(QToolBar* tb) {
  tb->addWidget(new QLabel(" Colour "));
  colorCombo_ = new QComboBox;
  colorCombo_->setToolTip("Colour mode  (C: next)");
  for (render::ColorMode m : render::allColorModes()) colorCombo_->addItem(render::colorModeLabel(m), int(m));
  connect(colorCombo_, QOverload<int>::of(&QComboBox::currentIndexChanged), this, [this](int i) {
    if (i < 0) return;
    const auto m = render::ColorMode(colorCombo_->itemData(i).toInt());
    if (m != mode_) setMode(m);
  });
  tb->addWidget(colorCombo_);
  tb->addWidget(new QLabel(" Size "));
  pointSizeSpin_ = new QDoubleSpinBox;
  pointSizeSpin_->setRange(1, 12);
  pointSizeSpin_->setSingleStep(0.5);
  pointSizeSpin_->setValue(pointSize_);
  pointSizeSpin_->setToolTip("Point size in pixels  (+ / -)");
  connect(pointSizeSpin_, QOverload<double>::of(&QDoubleSpinBox::valueChanged), this, [this](double v) {
    applyPointSize(float(v));
    render();
    saveToSession();
  });
  tb->addWidget(pointSizeSpin_);
  edlCheck_ = new QCheckBox("EDL");
  edlCheck_->setToolTip("Eye-dome lighting: shade points by depth, shapes read better  (L)");
  connect(edlCheck_, &QCheckBox::toggled, this, [this](bool on) {
    applyEyeDomeLighting(on);
    render();
    saveToSession();
  });
  tb->addWidget(edlCheck_);
  edlCheck_->setChecked(true);  // on by default: roofs and walls read at a glance (L toggles)
}

void ViewPainter::setMode(render::ColorMode mode) {
  mode_ = mode;
  showModeInCombo();
  recolor();
  highlight(false);
  saveToSession();
}

void ViewPainter::nextMode() {
  const int n = colorCombo_->count();
  auto* items = qobject_cast<QStandardItemModel*>(colorCombo_->model());
  for (int step = 1; step <= n; ++step) {
    const int i = (colorCombo_->currentIndex() + step) % n;
    if (!items || items->item(i)->isEnabled()) {
      colorCombo_->setCurrentIndex(i);
      return;
    }
  }
}

void ViewPainter::changePointSize(double by) { pointSizeSpin_->setValue(pointSizeSpin_->value() + by); }

void ViewPainter::toggleEyeDomeLighting() { edlCheck_->toggle(); }

void ViewPainter::showModeInCombo() {
  const int i = colorCombo_->findData(int(mode_));
  if (i >= 0 && colorCombo_->currentIndex() != i) {
    QSignalBlocker b(colorCombo_);
    colorCombo_->setCurrentIndex(i);
  }
}

void ViewPainter::applyPointSize(float size) {
  pointSize_ = size;
  if (pointSizeSpin_->value() != double(size)) {
    QSignalBlocker block(pointSizeSpin_);
    pointSizeSpin_->setValue(size);
  }
  view1_->setPointSize(size);
  view2_->setPointSize(size);
}

void ViewPainter::applyEyeDomeLighting(bool on) {
  if (edlCheck_->isChecked() != on) {
    QSignalBlocker block(edlCheck_);
    edlCheck_->setChecked(on);
  }
  view1_->setEyeDomeLighting(on);
  view2_->setEyeDomeLighting(on);
}

void ViewPainter::adoptPairDefaults(double density, const nlohmann::json& sessionView) {
  // Sparse clouds (airborne at < 2 points / m^2) read better with bigger points.
  if (!sessionView.contains("point_size")) applyPointSize(density < 2.0 ? 3.0f : 2.0f);
  // Eye-dome lighting shades a pixel by the depth of its neighbours: on a sparse airborne cloud
  // (Toronto: 1.5 points / m^2) most neighbours of a point are background, every point gets a
  // dark rim and the whole view turns near black; it helps from ~4 points / m^2 (L toggles).
  if (!sessionView.contains("eye_dome_lighting")) applyEyeDomeLighting(density >= 4.0);
  // Reviewing changes: the height change tells most at a glance (the analyst switches with C).
  if (!sessionView.contains("color")) {
    mode_ = render::ColorMode::HeightChange;
    showModeInCombo();
  }
}

void ViewPainter::saveToSession() {
  if (!doc_.session) return;
  nlohmann::json v = doc_.session->view();
  v["color"] = render::colorModeName(mode_);
  v["point_size"] = pointSize_;
  v["eye_dome_lighting"] = edlCheck_->isChecked();
  if (v == doc_.session->view()) return;
  try {
    doc_.session->setView(v);
  } catch (const std::exception& e) {
    commands_.showMessage(e.what(), 6000);
  }
}

void ViewPainter::restoreFromSession() {
  const nlohmann::json& v = doc_.session->view();
  if (v.contains("color") && v["color"].is_string())
    if (auto m = render::colorModeFromName(v["color"].get<std::string>())) {
      mode_ = *m;
      showModeInCombo();
    }
  if (v.contains("point_size") && v["point_size"].is_number()) applyPointSize(v["point_size"].get<float>());
  if (v.contains("eye_dome_lighting") && v["eye_dome_lighting"].is_boolean())
    applyEyeDomeLighting(v["eye_dome_lighting"].get<bool>());
}

void ViewPainter::recolor() {
  if (!doc_.pair || !view1_->scene()) return;
  const EpochPair& pair = *doc_.pair->pair;
  const ReviewSession* session = doc_.session.get();
  std::vector<std::int32_t> classOf2, classOf1;
  if (doc_.clusters && session) {
    // The mapping is small (K entries): a dense table by cluster id.
    std::int32_t maxId = 0;
    for (const auto& st : session->clusters().clusters) maxId = std::max(maxId, st.id);
    std::vector<std::int32_t> cls(std::size_t(maxId) + 1, -1);
    for (const auto& [id, code] : session->mapping())
      if (id >= 0 && id <= maxId) cls[std::size_t(id)] = code;
    auto classOfId = [&](std::int32_t id) { return id >= 0 && id <= maxId ? cls[std::size_t(id)] : -1; };
    const auto& ids = doc_.clusters->clusterOfPoint;
    classOf2.resize(ids.size());
    for (std::size_t i = 0; i < ids.size(); ++i) classOf2[i] = classOfId(ids[i]);
    classOf1.resize(doc_.clusterOf1.size());
    for (std::size_t i = 0; i < doc_.clusterOf1.size(); ++i) classOf1[i] = classOfId(doc_.clusterOf1[i]);
  }
  render::ColorInputs in2;
  in2.cloud = &pair.epoch2();
  in2.clusterOfPoint = doc_.clusters ? &doc_.clusters->clusterOfPoint : nullptr;
  in2.classOfPoint = classOf2.empty() ? nullptr : &classOf2;
  in2.refinedClassOfPoint = doc_.refinedClass2.empty() ? nullptr : &doc_.refinedClass2;
  in2.heightChange = &doc_.pair->heightChange2;
  in2.classes = stylesOf(doc_.currentSchema());
  in2.displayIndex = &view2_->scene()->displayIndex();
  render::ColorInputs in1 = in2;
  in1.cloud = &pair.epoch1();
  in1.refinedClassOfPoint = nullptr;  // refine classes epoch-2 points only
  in1.clusterOfPoint = doc_.clusterOf1.empty() ? nullptr : &doc_.clusterOf1;
  in1.classOfPoint = classOf1.empty() ? nullptr : &classOf1;
  in1.heightChange = &doc_.pair->heightChange1;
  in1.displayIndex = &view1_->scene()->displayIndex();
  // Only the modes this pair has data for can be chosen (RGB, intensity... depend on the files).
  const auto avail = render::availableModes(in2);
  if (auto* items = qobject_cast<QStandardItemModel*>(colorCombo_->model()))
    for (int i = 0; i < colorCombo_->count(); ++i) {
      const auto m = render::ColorMode(colorCombo_->itemData(i).toInt());
      items->item(i)->setEnabled(std::find(avail.begin(), avail.end(), m) != avail.end());
    }
  if (std::find(avail.begin(), avail.end(), mode_) == avail.end()) {
    mode_ = render::ColorMode::Elevation;
    showModeInCombo();
  }
  render::ColorScale scale1;
  std::vector<std::uint8_t> rgb2 = render::computeColors(mode_, in2, &scale2_);
  std::vector<std::uint8_t> rgb1 = render::computeColors(mode_, in1, &scale1);
  colourOnEpoch2Range(in1, rgb1);
  view2_->scene()->setGroups(doc_.clusters ? doc_.clusters->clusterOfPoint : std::vector<std::int32_t>{});
  view1_->scene()->setGroups(doc_.clusterOf1);
  view2_->setColors(std::move(rgb2));
  view1_->setColors(std::move(rgb1));
  view2_->setLegend(scale2_);
  // Categories may differ between the epochs (epoch 1 had vegetation codes epoch 2 lacks): each
  // view lists its own; ramps share epoch 2's range, drawn once.
  view1_->setLegend(scale1.categorical ? scale1 : render::ColorScale{});
}

void ViewPainter::colourOnEpoch2Range(const render::ColorInputs& in1, std::vector<std::uint8_t>& rgb1) const {
  if (mode_ != render::ColorMode::Elevation && mode_ != render::ColorMode::Intensity) return;
  const PointCloud& e1 = *in1.cloud;
  const auto* idx = in1.displayIndex;
  const AttributeChannel* inten = mode_ == render::ColorMode::Intensity ? e1.find(attr::Intensity) : nullptr;
  if (mode_ == render::ColorMode::Intensity && !inten) return;
  const std::size_t n = idx->empty() ? e1.size() : idx->size();
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = idx->empty() ? j : (*idx)[j];
    const double v = inten ? inten->value(i) : e1.position(i).z();
    const double t = std::clamp((v - scale2_.min) / (scale2_.max - scale2_.min), 0.0, 1.0);
    const auto& c = scale2_.ramp[std::min(scale2_.ramp.size() - 1, std::size_t(t * double(scale2_.ramp.size() - 1) + 0.5))];
    for (int k = 0; k < 3; ++k) rgb1[3 * j + std::size_t(k)] = c[std::size_t(k)];
  }
}

void ViewPainter::highlight(bool frame) {
  if (!doc_.pair || !view1_->scene()) return;
  const auto cur = doc_.session ? doc_.session->current() : std::nullopt;
  // Rewrites the colours of the cluster lit before and of this one only (groups set by recolor).
  const std::optional<std::int32_t> lit = cur && doc_.clusters ? std::optional<std::int32_t>(*cur) : std::nullopt;
  view2_->scene()->highlightGroup(lit);
  view1_->scene()->highlightGroup(lit);
  if (frame) frameCurrent();
  updateInfo();
  render();
}

// The views' info lines: the current cluster, its numbers and its class.
void ViewPainter::updateInfo() {
  const ReviewSession* s = doc_.session.get();
  const auto cur = s ? s->current() : std::nullopt;
  if (cur) {
    const ClusterStats* st = s->cluster(*cur);
    const int code = s->classOf(*cur);
    const QString cls = code == kUnassigned ? QString("unnamed") : QString::fromStdString(s->schema().nameOf(code));
    if (st) {
      view2_->setInfo(QString("cluster %1  (%2 / %3)   %L4 points   %5 m²   Δz %6 m   → %7")
                          .arg(*cur).arg(s->currentPosition() + 1).arg(s->reviewOrder().size())
                          .arg(qlonglong(st->points)).arg(st->planArea, 0, 'f', 0).arg(st->meanHeightChange, 0, 'f', 2).arg(cls));
      view1_->setInfo(QString("epoch-1 points under cluster %1").arg(*cur));
    }
  } else {
    view1_->setInfo({});
    view2_->setInfo(doc_.clusters ? QString() : QString("no clusters yet: open a clusters file or run k-means (toolbar)"));
  }
}

std::vector<std::uint8_t> ViewPainter::highlightMask2() const {
  return view2_->scene() ? view2_->scene()->highlightMask() : std::vector<std::uint8_t>{};
}

std::vector<std::uint8_t> ViewPainter::highlightMask1() const {
  return view1_->scene() ? view1_->scene()->highlightMask() : std::vector<std::uint8_t>{};
}

void ViewPainter::frameCurrent() {
  if (!doc_.pair || !doc_.session || !doc_.session->current() || !view2_->scene()) return;
  // The 5th..95th percentile box of the cluster's drawn points: a few stray points far away (a
  // k-means cluster is not spatially compact) must not zoom the camera out to the whole tile.
  render::PointScene* scene = view2_->scene();
  const float* p = static_cast<const float*>(scene->polyData()->GetPoints()->GetVoidPointer(0));
  std::vector<float> c[3];
  for (std::uint32_t j : scene->highlightedPoints())
    for (int k = 0; k < 3; ++k) c[k].push_back(p[3 * std::size_t(j) + k]);
  if (c[0].empty()) return;
  double b[6];
  for (int k = 0; k < 3; ++k) {
    auto& v = c[k];
    const std::size_t lo = v.size() * 5 / 100, hi = std::min(v.size() - 1, v.size() * 95 / 100);
    std::nth_element(v.begin(), v.begin() + long(lo), v.end());
    b[2 * k] = v[lo];
    std::nth_element(v.begin(), v.begin() + long(hi), v.end());
    b[2 * k + 1] = v[hi];
  }
  render::frameBounds(view1_->renderer()->GetActiveCamera(), b);
}

void ViewPainter::setPreview(bool on) {
  view1_->setPreview(on);
  view2_->setPreview(on);
}

void ViewPainter::beginCommand(bool quick) {
  commandClock_.start();
  timing_ = true;
  quickRender_ = quick;
}

void ViewPainter::endCommand() {
  timing_ = false;
  quickRender_ = false;
}

void ViewPainter::render() {
  if (!view1_->scene()) return;
  const bool quick = quickRender_ && (view1_->scene()->previewActor() || view2_->scene()->previewActor());
  quickRender_ = false;
  if (quick) {
    setPreview(true);
    settleTimer_->start();  // restarted by every key: full clouds once the keys pause
  }
  // One clipping range for both views (they share the camera): the union of what they draw.
  double b1[6], b2[6];
  view1_->scene()->polyData()->GetBounds(b1);
  view2_->scene()->polyData()->GetBounds(b2);
  const double u[6] = {std::min(b1[0], b2[0]), std::max(b1[1], b2[1]), std::min(b1[2], b2[2]),
                       std::max(b1[3], b2[3]), std::min(b1[4], b2[4]), std::max(b1[5], b2[5])};
  view1_->renderer()->ResetCameraClippingRange(const_cast<double*>(u));
  view1_->renderNow();
  view2_->renderNow();
  if (timing_) {
    timing_ = false;
    lastRedrawMs_ = commandClock_.nsecsElapsed() / 1e6;
    emit redrawn(lastRedrawMs_);
  }
}

void ViewPainter::saveSnapshots(const QString& path1, const QString& path2) {
  render::savePng(view1_->window(), path1.toStdString());
  render::savePng(view2_->window(), path2.toStdString());
}

}  // namespace dc3dcd::ui
