#include "views/training_curves.h"

#include <cmath>

#include <vtkAxis.h>
#include <vtkChartMatrix.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPlotPoints.h>
#include <vtkRenderer.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>
#include <vtkVector.h>

namespace dc3dcd::ui {

namespace {
struct SeriesStyle {
  const char* column;
  const char* title;
  unsigned char r, g, b;
};
// Column 0 is the epoch.
constexpr SeriesStyle kSeries[] = {
    {"loss", "Loss (weighted NLL)", 230, 120, 40},
    {"nmi_previous", "NMI with the previous epoch", 70, 150, 230},
    {"size_entropy_ratio", "Cluster-size entropy / ln K", 90, 190, 110},
    {"empty_clusters", "Empty clusters", 210, 80, 90},
};

vtkVector2i cellOf(int series) { return vtkVector2i(series % 2, 1 - series / 2); }
}  // namespace

TrainingCurves::TrainingCurves(QWidget* parent) : QVTKOpenGLNativeWidget(parent) {
  window_ = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
  // No multisampling (as the cloud views): with VTK's default 8 samples a software rasteriser
  // (llvmpipe) spent 110 ms of the GUI thread's CPU on the panel's first paint instead of 62, and
  // redrew the charts after every epoch at that price while the worker trained (bench_studio_train).
  window_->SetMultiSamples(0);
  setRenderWindow(window_);
  view_ = vtkSmartPointer<vtkContextView>::New();
  view_->SetRenderWindow(window_);
  view_->SetInteractor(interactor());
  view_->GetRenderer()->SetBackground(1, 1, 1);
  table_ = vtkSmartPointer<vtkTable>::New();
  auto addColumn = [this](const char* name) {
    vtkNew<vtkDoubleArray> a;
    a->SetName(name);
    table_->AddColumn(a);
  };
  addColumn("epoch");
  for (const SeriesStyle& s : kSeries) addColumn(s.column);

  matrix_ = vtkSmartPointer<vtkChartMatrix>::New();
  matrix_->SetSize(vtkVector2i(2, 2));
  matrix_->SetGutter(vtkVector2f(50.0f, 70.0f));  // room for the x titles above the lower titles
  view_->GetScene()->AddItem(matrix_);
  for (int s = 0; s < SeriesCount; ++s) {
    vtkChart* c = matrix_->GetChart(cellOf(s));
    c->SetTitle(kSeries[s].title);
    c->GetTitleProperties()->SetFontSize(12);
    vtkPlot* line = c->AddPlot(vtkChart::LINE);
    line->SetInputData(table_, 0, s + 1);
    line->SetColor(kSeries[s].r, kSeries[s].g, kSeries[s].b, 255);
    line->SetWidth(2.0f);
    if (auto* points = vtkPlotPoints::SafeDownCast(line)) points->SetMarkerStyle(vtkPlotPoints::CIRCLE);
    c->GetAxis(vtkAxis::BOTTOM)->SetTitle("epoch");
    c->GetAxis(vtkAxis::LEFT)->SetTitle("");
  }
}

TrainingCurves::~TrainingCurves() = default;

void TrainingCurves::setLog(const std::vector<EpochRecord>& log) {
  log_ = log;
  fillTable(log);
  update();  // drawn at the next paint (once, however many epochs arrived meanwhile)
}

// The first paint draws two made-up epochs before the real log: a software renderer (llvmpipe)
// compiles the shaders of lines, markers and labels the first time it draws them, and that
// compilation otherwise landed in the first epochs' redraws, on the GUI thread while the worker
// trained, instead of here, when the panel opens.
void TrainingCurves::paintGL() {
  if (!primed_) {
    primed_ = true;
    std::vector<EpochRecord> primer(2);
    for (int i = 0; i < 2; ++i) {
      primer[std::size_t(i)].epoch = i + 1;
      primer[std::size_t(i)].loss = 2.0 - i;
      primer[std::size_t(i)].nmiPrevious = 0.5 + 0.25 * i;
      primer[std::size_t(i)].sizeEntropyRatio = 0.5 + 0.25 * i;
      primer[std::size_t(i)].emptyClusters = 2 - i;
    }
    fillTable(primer);
    QVTKOpenGLNativeWidget::paintGL();
    fillTable(log_);
  }
  QVTKOpenGLNativeWidget::paintGL();
}

void TrainingCurves::fillTable(const std::vector<EpochRecord>& log) {
  table_->SetNumberOfRows(vtkIdType(log.size()));
  for (std::size_t i = 0; i < log.size(); ++i) {
    const EpochRecord& r = log[i];
    const double values[] = {double(r.epoch), r.loss, r.nmiPrevious, r.sizeEntropyRatio, double(r.emptyClusters)};
    for (int c = 0; c < 5; ++c) vtkDoubleArray::SafeDownCast(table_->GetColumn(c))->SetValue(vtkIdType(i), values[c]);
  }
  for (int c = 0; c < 5; ++c) table_->GetColumn(c)->Modified();
  table_->Modified();
  // Whole epochs on the x axis; the ratios on [0, 1], the others fitted.
  const double last = log.empty() ? 1.0 : std::max(2.0, double(log.back().epoch));
  for (int s = 0; s < SeriesCount; ++s) {
    auto* c = chart(Series(s));
    c->GetAxis(vtkAxis::BOTTOM)->SetBehavior(vtkAxis::FIXED);
    c->GetAxis(vtkAxis::BOTTOM)->SetRange(1.0, last);
    if (s == Nmi || s == SizeEntropy) {
      c->GetAxis(vtkAxis::LEFT)->SetBehavior(vtkAxis::FIXED);
      c->GetAxis(vtkAxis::LEFT)->SetRange(0.0, 1.0);
    }
    // A line needs two points (VTK complains otherwise): drawn from the second finite value on.
    int finite = 0;
    for (vtkIdType i = 0; i < table_->GetNumberOfRows(); ++i) finite += std::isfinite(value(Series(s), int(i)));
    c->GetPlot(0)->SetVisible(finite >= 2);
    c->RecalculateBounds();
  }
}

int TrainingCurves::epochs() const { return int(table_->GetNumberOfRows()); }

double TrainingCurves::value(Series s, int row) const {
  return vtkDoubleArray::SafeDownCast(table_->GetColumn(int(s) + 1))->GetValue(row);
}

vtkChartXY* TrainingCurves::chart(Series s) const { return vtkChartXY::SafeDownCast(matrix_->GetChart(cellOf(int(s)))); }

}  // namespace dc3dcd::ui
