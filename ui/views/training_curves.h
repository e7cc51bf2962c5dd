// Live curves of a DC3DCD training (one point per epoch, resumed epochs included): the loss, the
// NMI between consecutive epochs' pseudo-labels (stability: near 1 once the clustering settles),
// the cluster-size entropy over ln K (1 = equal sizes) and the empty clusters. A vtkChartMatrix of
// four vtkChartXY in one QVTKOpenGLNativeWidget; setLog() replaces the table (cheap: a few rows).
#pragma once

#include <QVTKOpenGLNativeWidget.h>
#include <vector>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkSmartPointer.h>

#include "train/epoch_record.h"

class vtkChartMatrix;
class vtkChartXY;
class vtkContextView;
class vtkGenericOpenGLRenderWindow;
class vtkTable;

namespace dc3dcd::ui {

class TrainingCurves : public QVTKOpenGLNativeWidget {
  Q_OBJECT
 public:
  enum Series { Loss, Nmi, SizeEntropy, EmptyClusters, SeriesCount };
  explicit TrainingCurves(QWidget* parent = nullptr);
  ~TrainingCurves() override;

  void setLog(const std::vector<EpochRecord>& log);
  void clear() { setLog({}); }
  // What is drawn (tests): the number of epochs plotted and a series' value at row `i`.
  int epochs() const;
  double value(Series s, int row) const;
  vtkChartXY* chart(Series s) const;
  vtkGenericOpenGLRenderWindow* window() const { return window_; }

 protected:
  void paintGL() override;

 private:
  void fillTable(const std::vector<EpochRecord>& log);
  std::vector<EpochRecord> log_;
  bool primed_ = false;
  vtkSmartPointer<vtkGenericOpenGLRenderWindow> window_;
  vtkSmartPointer<vtkContextView> view_;
  vtkSmartPointer<vtkChartMatrix> matrix_;
  vtkSmartPointer<vtkTable> table_;
};

}  // namespace dc3dcd::ui
