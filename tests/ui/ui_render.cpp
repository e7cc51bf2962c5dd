// Rendering tests in F3D's style: offscreen snapshots of a fixed simulated tile at a fixed camera,
// compared with baseline PNGs (tests/ui/baselines/) under a threshold (uitest::compareWithBaseline;
// a failing image is kept in the build folder, Testing/Temporary/<name>.png, for inspection —
// commit it as the new baseline when the change is intended). Plus `dc3dcd render` through the
// binary, and the display subset that keeps every cluster.
#include <QApplication>
#include <QDir>
#include <QFile>
#include <QProcess>
#include <QSurfaceFormat>
#include <QTemporaryDir>
#include <QTest>
#include <QVTKOpenGLNativeWidget.h>
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>

#include "render/point_colors.h"
#include "render/point_scene.h"
#include "sim/city_simulator.h"
#include "eval/class_schema.h"
#include "io/cloud_io.h"
#include "ui_support.h"

using namespace dc3dcd;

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
    const QString failure = uitest::compareWithBaseline(out, name);
    if (!failure.isEmpty()) QFAIL(qPrintable(failure));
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

  // Level of detail for display: the even subset plus what keeps every cluster on screen.
  void displaySubsetKeepsEveryCluster() {
    // 100 k points: cluster 0 everywhere, cluster 1 only 5 points at even indices the stride
    // misses (1, 3, ..., 9), cluster 2 a run of 200.
    std::vector<std::int32_t> g(100000, 0);
    for (int i = 1; i <= 9; i += 2) g[std::size_t(i)] = 1;
    for (int i = 50000; i < 50200; ++i) g[std::size_t(i)] = 2;
    g[7] = -1;  // no cluster: never added for its own sake
    QVERIFY(render::representativeIndex(g, 200000).empty());  // under budget: everything drawn
    const auto idx = render::representativeIndex(g, 1000, 64);
    QVERIFY(std::is_sorted(idx.begin(), idx.end()));
    QVERIFY(std::adjacent_find(idx.begin(), idx.end()) == idx.end());
    std::map<std::int32_t, int> per;
    for (auto i : idx) ++per[g[i]];
    QCOMPARE(per[1], 4);                 // all of its (non -1) points: fewer than 64
    QVERIFY(per[2] >= 64 && per[2] < 70);  // topped up to 64 (the stride gave 2)
    QVERIFY(per[0] >= 990);              // the even subset itself is kept
    QVERIFY(idx.size() < 1100);
    QCOMPARE(render::decimationIndex(100000, 1000).size(), std::size_t(1000));
  }

  // A key press rewrites only two clusters' colours: after any sequence of switches the drawn
  // colours are exactly applyHighlight's of the whole mask, in the full set and in the preview.
  void highlightSwitchEqualsFullRecolour() {
    render::PointScene scene(sim_.epoch2, {}, /*previewBudget=*/500);
    QVERIFY(scene.previewActor() != nullptr);
    render::ColorInputs in;
    in.cloud = &sim_.epoch2;
    const std::vector<std::uint8_t> base = render::computeColors(render::ColorMode::Elevation, in);
    scene.setGroups(clusters_);
    scene.setColors(base);
    auto expect = [&](std::optional<std::int32_t> g) {
      std::vector<std::uint8_t> mask, lit;
      if (g) {
        mask.resize(clusters_.size());
        for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = clusters_[i] == *g;
      }
      render::applyHighlight(base, mask, 0.8f, lit);
      return lit;
    };
    const std::int32_t maxId = *std::max_element(clusters_.begin(), clusters_.end());
    QVERIFY(maxId >= 2);
    const std::optional<std::int32_t> order[] = {std::nullopt, 0, 2, 1, 1, maxId + 5, 0, std::nullopt, 2};
    for (const auto& g : order) {
      scene.highlightGroup(g);
      const std::vector<std::uint8_t> want = expect(g);
      std::size_t wrong = 0;
      for (std::size_t j = 0; j < scene.displayedCount(); ++j) {
        const render::Rgb c = scene.drawnColor(j);
        wrong += c[0] != want[3 * j] || c[1] != want[3 * j + 1] || c[2] != want[3 * j + 2];
      }
      QCOMPARE(wrong, std::size_t(0));
      const std::vector<std::uint8_t> mask = scene.highlightMask();
      QCOMPARE(mask.empty(), !g.has_value());
      if (g) {
        QCOMPARE(std::size_t(std::count(mask.begin(), mask.end(), 1)),
                 std::size_t(std::count(clusters_.begin(), clusters_.end(), *g)));
        QCOMPARE(scene.highlightedPoints().size(), std::size_t(std::count(mask.begin(), mask.end(), 1)));
      }
      // The preview draws the same colours for its points.
      QVERIFY(scene.previewCount() > 0);
      for (std::size_t k = 0; k < scene.previewCount(); ++k)
        QVERIFY(scene.previewColor(k) == scene.drawnColor(scene.previewDrawnIndex(k)));
    }
    // New groups (a split): the lit points follow them.
    std::vector<std::int32_t> split = clusters_;
    for (std::size_t i = 0; i < split.size(); i += 2)
      if (split[i] == 2) split[i] = maxId + 1;
    scene.setGroups(split);
    QCOMPARE(scene.highlightedPoints().size(), std::size_t(std::count(split.begin(), split.end(), 2)));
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
