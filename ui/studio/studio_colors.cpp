// StudioWindow's colouring and highlight: colour modes of both views, the current cluster lit (and
// the epoch-1 points under it), framing, the info lines and the draw itself.
#include "studio/studio_window.h"

#include <QAction>
#include <QApplication>
#include <QCheckBox>
#include <QCloseEvent>
#include <QComboBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QDragEnterEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QIcon>
#include <QPixmap>
#include <QMimeData>
#include <QProgressBar>
#include <QPushButton>
#include <QScreen>
#include <QSettings>
#include <QStandardItemModel>
#include <QTimer>
#include <QSortFilterProxyModel>
#include <QSpinBox>
#include <QSplitter>
#include <QStatusBar>
#include <QTableView>
#include <QTabWidget>
#include <QTreeView>
#include <QToolBar>
#include <QToolButton>
#include <QVBoxLayout>

#include <vtkCamera.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkRenderer.h>

#include <filesystem>
#include <map>

#include "common/error.h"
#include "review/class_map_clusters.h"
#include "review/session_files.h"
#include "review/work_folder.h"
#include "studio/cluster_table_model.h"
#include "studio/export_dialog.h"
#include "studio/group_tree_model.h"
#include "studio/schema_dialog.h"
#include "studio/shortcut_overlay.h"
#include "studio/studio_parts.h"
#include "studio/train_dialog.h"
#include "views/cloud_view.h"
#include "views/training_curves.h"
#include "workflow/change_map_export.h"
#include "workflow/epoch_files.h"
namespace dc3dcd::ui {

namespace fs = std::filesystem;

void StudioWindow::setColorMode(render::ColorMode mode) {
  mode_ = mode;
  const int i = colorCombo_->findData(int(mode));
  if (i >= 0 && colorCombo_->currentIndex() != i) {
    QSignalBlocker b(colorCombo_);
    colorCombo_->setCurrentIndex(i);
  }
  recolor();
  highlight(false);
  saveViewToSession();
}

void StudioWindow::recolor() {
  if (!pair_ || !view1_->scene()) return;
  const EpochPair& pair = *pair_->pair;
  const std::vector<render::ClassStyle> styles = stylesOf(session_ ? session_->schema() : schema_);
  classOf2_.clear();
  classOf1_.clear();
  if (clusters_ && session_) {
    const auto& ids = clusters_->clusterOfPoint;
    classOf2_.resize(ids.size());
    // The mapping is small (K entries): a dense table by cluster id.
    std::int32_t maxId = 0;
    for (const auto& st : session_->clusters().clusters) maxId = std::max(maxId, st.id);
    std::vector<std::int32_t> cls(std::size_t(maxId) + 1, -1);
    for (const auto& [id, code] : session_->mapping())
      if (id >= 0 && id <= maxId) cls[std::size_t(id)] = code;
    auto classOfId = [&](std::int32_t id) { return id >= 0 && id <= maxId ? cls[std::size_t(id)] : -1; };
    for (std::size_t i = 0; i < ids.size(); ++i) classOf2_[i] = classOfId(ids[i]);
    classOf1_.resize(clusterOf1_.size());
    for (std::size_t i = 0; i < clusterOf1_.size(); ++i) classOf1_[i] = classOfId(clusterOf1_[i]);
  }
  render::ColorInputs in2;
  in2.cloud = &pair.epoch2();
  in2.clusterOfPoint = clusters_ ? &clusters_->clusterOfPoint : nullptr;
  in2.classOfPoint = classOf2_.empty() ? nullptr : &classOf2_;
  in2.refinedClassOfPoint = refinedClass2_.empty() ? nullptr : &refinedClass2_;
  in2.heightChange = &pair_->heightChange2;
  in2.classes = styles;
  in2.displayIndex = &view2_->scene()->displayIndex();
  render::ColorInputs in1 = in2;
  in1.cloud = &pair.epoch1();
  in1.refinedClassOfPoint = nullptr;  // refine classes epoch-2 points only
  in1.clusterOfPoint = clusterOf1_.empty() ? nullptr : &clusterOf1_;
  in1.classOfPoint = classOf1_.empty() ? nullptr : &classOf1_;
  in1.heightChange = &pair_->heightChange1;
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
    QSignalBlocker block(colorCombo_);
    colorCombo_->setCurrentIndex(colorCombo_->findData(int(mode_)));
  }
  render::ColorScale scale1;
  base2_ = render::computeColors(mode_, in2, &scale2_);
  base1_ = render::computeColors(mode_, in1, &scale1);
  // Elevation shares one range in both views (the same colour is the same height).
  if (mode_ == render::ColorMode::Elevation || mode_ == render::ColorMode::Intensity) {
    // recompute epoch 1 against epoch 2's range: simplest through the ramp itself
    const auto& e1 = pair.epoch1();
    const auto* idx = in1.displayIndex;
    const std::size_t n = idx->empty() ? e1.size() : idx->size();
    const AttributeChannel* inten = mode_ == render::ColorMode::Intensity ? e1.find(attr::Intensity) : nullptr;
    if (mode_ == render::ColorMode::Elevation || inten) {
      for (std::size_t j = 0; j < n; ++j) {
        const std::size_t i = idx->empty() ? j : (*idx)[j];
        const double v = inten ? inten->value(i) : e1.position(i).z();
        double t = (v - scale2_.min) / (scale2_.max - scale2_.min);
        t = std::clamp(t, 0.0, 1.0);
        const auto& c = scale2_.ramp[std::min(scale2_.ramp.size() - 1, std::size_t(t * double(scale2_.ramp.size() - 1) + 0.5))];
        base1_[3 * j] = c[0];
        base1_[3 * j + 1] = c[1];
        base1_[3 * j + 2] = c[2];
      }
    }
  }
  view2_->scene()->setGroups(clusters_ ? clusters_->clusterOfPoint : std::vector<std::int32_t>{});
  view1_->scene()->setGroups(clusterOf1_);
  view2_->setColors(std::move(base2_));
  view1_->setColors(std::move(base1_));
  view2_->setLegend(scale2_);
  // Categories may differ between the epochs (epoch 1 had vegetation codes epoch 2 lacks): each
  // view lists its own; ramps share epoch 2's range, drawn once.
  view1_->setLegend(scale1.categorical ? scale1 : render::ColorScale{});
}

void StudioWindow::highlight(bool frame) {
  if (!pair_ || !view1_->scene()) return;
  const auto cur = session_ ? session_->current() : std::nullopt;
  // Rewrites the colours of the cluster lit before and of this one only (groups set by recolor).
  const std::optional<std::int32_t> lit = cur && clusters_ ? std::optional<std::int32_t>(*cur) : std::nullopt;
  view2_->scene()->highlightGroup(lit);
  view1_->scene()->highlightGroup(lit);
  if (frame) frameCurrent();
  updateViewInfo();
  renderViews();
}

// The views' info lines: the current cluster, its numbers and its class.

void StudioWindow::updateViewInfo() {
  const auto cur = session_ ? session_->current() : std::nullopt;
  if (cur && session_) {
    const ClusterStats* st = session_->cluster(*cur);
    const int code = session_->classOf(*cur);
    const QString cls = code == kUnassigned ? QString("unnamed") : QString::fromStdString(session_->schema().nameOf(code));
    if (st) {
      view2_->setInfo(QString("cluster %1  (%2 / %3)   %L4 points   %5 m²   Δz %6 m   → %7")
                          .arg(*cur).arg(session_->currentPosition() + 1).arg(session_->reviewOrder().size())
                          .arg(qlonglong(st->points)).arg(st->planArea, 0, 'f', 0).arg(st->meanHeightChange, 0, 'f', 2).arg(cls));
      view1_->setInfo(QString("epoch-1 points under cluster %1").arg(*cur));
    }
  } else {
    view1_->setInfo({});
    view2_->setInfo(clusters_ ? QString() : QString("no clusters yet: open a clusters file or run k-means (toolbar)"));
  }
}

std::vector<std::uint8_t> StudioWindow::highlightMask2() const {
  return view2_->scene() ? view2_->scene()->highlightMask() : std::vector<std::uint8_t>{};
}

std::vector<std::uint8_t> StudioWindow::highlightMask1() const {
  return view1_->scene() ? view1_->scene()->highlightMask() : std::vector<std::uint8_t>{};
}

void StudioWindow::frameCurrent() {
  if (!pair_ || !session_ || !session_->current() || !view2_->scene()) return;
  // The 2nd..98th percentile box of the cluster's drawn points: a few stray points far away (a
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

void StudioWindow::setPreview(bool on) {
  view1_->setPreview(on);
  view2_->setPreview(on);
}

void StudioWindow::renderViews() {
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
    lastRedrawMs_ = actionClock_.nsecsElapsed() / 1e6;
    emit redrawn(lastRedrawMs_);
  }
}

void StudioWindow::saveSnapshots(const QString& path1, const QString& path2) {
  render::savePng(view1_->window(), path1.toStdString());
  render::savePng(view2_->window(), path2.toStdString());
}

}  // namespace dc3dcd::ui
