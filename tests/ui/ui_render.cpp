// Rendering tests in F3D's style: offscreen snapshots of a fixed simulated tile at a fixed camera,
// compared with baseline PNGs (tests/ui/baselines/) under a threshold; a failing image is kept in
// the build folder (Testing/Temporary/<name>.png) for inspection — commit it as the new baseline
// when the change is intended. Plus `dc3dcd render` through the binary.
#include <QApplication>
#include <QDir>
#include <QFile>
#include <QProcess>
#include <QSurfaceFormat>
#include <QTemporaryDir>
#include <QTest>
#include <QVTKOpenGLNativeWidget.h>
#include <cmath>

#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>

#include "render/point_colors.h"
#include "render/point_scene.h"
#include "sim/city_simulator.h"
#include "eval/class_schema.h"
#include "io/cloud_io.h"

using namespace dc3dcd;

namespace {

const QString kBaselines = QStringLiteral(DC3DCD_SOURCE_DIR "/tests/ui/baselines");
const QString kTemporary = QStringLiteral(DC3DCD_BINARY_DIR "/Testing/Temporary");

// Share of pixels whose colour differs by more than 24 (of 255) in any channel; 1 when the
// images differ in size or cannot be read.
double differingPixels(const QString& a, const QString& b) {
  vtkNew<vtkPNGReader> ra, rb;
  ra->SetFileName(a.toUtf8().constData());
  rb->SetFileName(b.toUtf8().constData());
  ra->Update();
  rb->Update();
  vtkImageData *ia = ra->GetOutput(), *ib = rb->GetOutput();
  int da[3], db[3];
  ia->GetDimensions(da);
  ib->GetDimensions(db);
  if (da[0] != db[0] || da[1] != db[1] || da[0] == 0 || ia->GetNumberOfScalarComponents() < 3 ||
      ib->GetNumberOfScalarComponents() < 3)
    return 1.0;
  const int ca = ia->GetNumberOfScalarComponents(), cb = ib->GetNumberOfScalarComponents();
  const auto* pa = static_cast<const unsigned char*>(ia->GetScalarPointer());
  const auto* pb = static_cast<const unsigned char*>(ib->GetScalarPointer());
  const long n = long(da[0]) * da[1];
  long bad = 0;
  for (long i = 0; i < n; ++i) {
    int d = 0;
    for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(pa[i * ca + k]) - int(pb[i * cb + k])));
    bad += d > 24;
  }
  return double(bad) / double(n);
}

}  // namespace

class RenderTest : public QObject {
  Q_OBJECT
  SimulatedPair sim_;
  std::vector<std::int32_t> clusters_;
  QTemporaryDir tmp_;

  render::SnapshotOptions fixedCamera() const {
    render::SnapshotOptions o;
    o.width = 400;
    o.height = 300;
    o.fixedCamera = true;
    // Offsets from the tile's origin: the 40 m tile seen from the south-west, 45 degrees down.
    o.focalPoint = {20, 20, 170};
    o.position = {-25, -25, 235};
    o.viewUp = {0, 0, 1};
    o.viewAngle = 30;
    o.pointSize = 2;
    return o;
  }

  // Renders, compares with the baseline `name`.png, keeps the image on failure.
  void check(const render::ColorInputs& in, const render::SnapshotOptions& o, const QString& name) {
    const QString out = tmp_.path() + "/" + name + ".png";
    render::renderSnapshot(in, o, out.toStdString());
    QVERIFY(QFile::exists(out));
    const QString baseline = kBaselines + "/" + name + ".png";
    QDir().mkpath(kTemporary);
    const QString kept = kTemporary + "/" + name + ".png";
    if (!QFile::exists(baseline)) {
      QFile::remove(kept);
      QFile::copy(out, kept);
      QFAIL(qPrintable("no baseline " + baseline + ": inspect " + kept + " and commit it"));
    }
    const double diff = differingPixels(out, baseline);
    qInfo("%s: %.3f %% of pixels differ from the baseline", qPrintable(name), 100 * diff);
    if (diff > 0.02) {
      QFile::remove(kept);
      QFile::copy(out, kept);
      QFAIL(qPrintable(QString("%1 differs from its baseline on %2 % of pixels (> 2 %): see %3")
                           .arg(name).arg(100 * diff, 0, 'f', 2).arg(kept)));
    }
  }

 private slots:
  void initTestCase() {
    CitySimOptions o;
    o.size = 40;
    o.seed = 11;
    sim_ = simulateCityPair(o);
    // Stand-in clusters: the simulated change label (so the picture is stable and meaningful).
    const auto& lab = sim_.epoch2.attribute(attr::ChangeLabel);
    clusters_.resize(sim_.epoch2.size());
    for (std::size_t i = 0; i < clusters_.size(); ++i) clusters_[i] = std::int32_t(lab.value(i));
  }

  void elevationMatchesBaseline() {
    render::ColorInputs in;
    in.cloud = &sim_.epoch2;
    check(in, fixedCamera(), "render_elevation");
  }

  void changeClassHighlightMatchesBaseline() {
    render::ColorInputs in;
    in.cloud = &sim_.epoch2;
    in.clusterOfPoint = &clusters_;
    in.classOfPoint = &clusters_;
    const ClassSchema s = ClassSchema::urb3dcd();
    for (int c = 0; c < s.size(); ++c) in.classes.push_back({c, s.names[std::size_t(c)], render::defaultClassColor(c)});
    render::SnapshotOptions o = fixedCamera();
    o.mode = render::ColorMode::ChangeClass;
    o.cluster = 0;  // the unchanged points highlighted, the changes dimmed
    check(in, o, "render_change_class_cluster0");
  }

  void renderCommand() {
    const QByteArray cli = qgetenv("DC3DCD_CLI");
    if (cli.isEmpty()) QSKIP("DC3DCD_CLI not set");
    const QString las = tmp_.path() + "/e2.las", png = tmp_.path() + "/cli.png";
    writeCloud(sim_.epoch2, las.toStdString());
    QProcess p;
    p.start(QString::fromUtf8(cli), {"render", las, "--color", "classification", "--width", "320", "--height", "240", "-o", png});
    QVERIFY(p.waitForFinished(120000));
    QVERIFY2(p.exitCode() == 0, p.readAllStandardError().constData());
    vtkNew<vtkPNGReader> r;
    r->SetFileName(png.toUtf8().constData());
    r->Update();
    int d[3];
    r->GetOutput()->GetDimensions(d);
    QCOMPARE(d[0], 320);
    QCOMPARE(d[1], 240);
    // A cluster that does not exist: exit 1, one line.
    p.start(QString::fromUtf8(cli), {"render", las, "--color", "elevation", "--cluster", "99", "-o", png});
    QVERIFY(p.waitForFinished(120000));
    QCOMPARE(p.exitCode(), 1);
    // No display: exit 1 with a line that says to use xvfb-run.
    QProcess q;
    QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
    env.remove("DISPLAY");
    q.setProcessEnvironment(env);
    q.start(QString::fromUtf8(cli), {"render", las, "-o", png});
    QVERIFY(q.waitForFinished(60000));
    QCOMPARE(q.exitCode(), 1);
    QVERIFY(q.readAllStandardError().contains("xvfb-run"));
  }
};

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  RenderTest t;
  return QTest::qExec(&t, argc, argv);
}

#include "ui_render.moc"
