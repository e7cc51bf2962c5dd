// The studio driven as an analyst drives it (QtTest, under xvfb-run): open a simulated pair with
// k-means clusters, name clusters with the keyboard (also with the focus inside a VTK view, where
// VTK's own key bindings must not fire), undo / redo, the overlay, export and read the LAS back,
// resume the session after the window is gone, a bad file, and the event loop's longest stall
// while k-means runs in the worker.
#include <QApplication>
#include <QFile>
#include <QByteArray>
#include <QSurfaceFormat>
#include <QTableView>
#include <QTimer>
#include <QVTKOpenGLNativeWidget.h>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <map>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkRenderer.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>

#include "io/cloud_io.h"
#include "studio/cluster_table_model.h"
#include "studio/group_tree_model.h"
#include <QComboBox>
#include <QDockWidget>
#include <QTreeView>
#include "studio/schema_dialog.h"
#include <QPushButton>
#include "studio/shortcut_overlay.h"
#include "ui_support.h"
#include "views/cloud_view.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;
using dc3dcd::ui::StudioWindow;

class StudioTest : public QObject {
  Q_OBJECT
  uitest::SimPair sim_;

  // Application shortcuts need an active window (Xvfb has no window manager to give it one).
  static void activate(QWidget& w) {
    w.activateWindow();
    QApplication::setActiveWindow(&w);
    QVERIFY(QTest::qWaitForWindowActive(&w));
  }

  std::unique_ptr<StudioWindow> openWindow(const QString& session) {
    auto w = std::make_unique<StudioWindow>();
    w->setDialogsEnabled(false);
    w->resize(1200, 700);
    w->show();
    activate(*w);
    QElapsedTimer t;
    t.start();
    w->open(sim_.epoch1, sim_.epoch2, sim_.clusters, session);
    if (!uitest::waitJob(*w)) {
      qWarning() << "open failed:" << w->lastError();
      return nullptr;
    }
    qInfo("open (load pair + clusters + statistics, %zu epoch-2 points): %lld ms", sim_.points2, (long long)t.elapsed());
    return w;
  }

 private slots:
  void initTestCase() { sim_ = uitest::makeSimPair(60, 12); }

  void keyboardReview() {
    const QString sessionPath = sim_.dir + "/review.session.json";
    QFile::remove(sessionPath);
    auto w = openWindow(sessionPath);
    QVERIFY(w);
    ReviewSession* s = w->session();
    QVERIFY(s);
    QCOMPARE(int(s->reviewOrder().size()), sim_.k);
    QCOMPARE(w->table()->model()->rowCount(), sim_.k);
    const auto order = s->reviewOrder();
    QCOMPARE(*s->current(), order[0]);
    // The highlight is exactly the current cluster's points (epoch 2).
    const auto& ids = w->clusters()->clusterOfPoint;
    std::size_t lit = 0, want = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) want += ids[i] == order[0];
    for (auto m : w->highlightMask2()) lit += m;
    QCOMPARE(lit, want);

    // Digit: class with that hotkey, then the next cluster.
    const int code1 = s->schema().ids[std::size_t(s->schema().indexOfHotkey('1'))];
    QTest::keyClick(w.get(), Qt::Key_1);
    QVERIFY2(w->lastError().isEmpty(), qPrintable(w->lastError()));
    QCOMPARE(s->classOf(order[0]), code1);
    QCOMPARE(*s->current(), order[1]);
    qInfo("key -> next cluster drawn: %.1f ms", w->lastRedrawMs());
    QVERIFY(w->lastRedrawMs() > 0);
    QTest::keyClick(w.get(), Qt::Key_N);
    QCOMPARE(*s->current(), order[2]);
    QTest::keyClick(w.get(), Qt::Key_Space);
    QCOMPARE(*s->current(), order[3]);
    QTest::keyClick(w.get(), Qt::Key_P);
    QCOMPARE(*s->current(), order[2]);
    QTest::keyClick(w.get(), Qt::Key_Backspace);
    QCOMPARE(*s->current(), order[1]);
    QTest::keyClick(w.get(), Qt::Key_2);
    QCOMPARE(s->classOf(order[1]), 2);
    QCOMPARE(*s->current(), order[2]);
    QVERIFY(w->progressLine().startsWith("2 / 12 clusters named"));
    // Undo restores class and cursor; redo re-applies.
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(s->classOf(order[1]), kUnassigned);
    QCOMPARE(*s->current(), order[1]);
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
    QCOMPARE(s->classOf(order[1]), 2);
    // U unassigns the current cluster.
    QTest::keyClick(w.get(), Qt::Key_P);
    QCOMPARE(*s->current(), order[1]);
    QTest::keyClick(w.get(), Qt::Key_U);
    QCOMPARE(s->classOf(order[1]), kUnassigned);
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(s->classOf(order[1]), 2);

    // Every action was saved: the file on disk has the mapping now.
    const ChangeMapping onDisk = readChangeMapping(sessionPath.toStdString());
    QCOMPARE(onDisk.classOf(order[0]), code1);
    QCOMPARE(onDisk.classOf(order[1]), 2);

    // The overlay: a card over the views that leaves them where they are.
    QVERIFY(!w->overlayVisible());
    const QRect view1Before = w->view1()->geometry(), view2Before = w->view2()->geometry();
    QTest::keyClick(w.get(), Qt::Key_Question);
    QVERIFY(w->overlayVisible());
    QCoreApplication::processEvents();
    QCOMPARE(w->view1()->geometry(), view1Before);
    QCOMPARE(w->view2()->geometry(), view2Before);
    {
      QWidget* card = w->findChild<ui::ShortcutOverlay*>();
      QVERIFY(card && card->isVisible());
      QVERIFY2(card->width() <= w->width() && card->height() <= w->height() && card->x() >= 0 && card->y() >= 0,
               qPrintable(QString("card %1 x %2 at %3, %4 in a window of %5 x %6").arg(card->width()).arg(card->height())
                              .arg(card->x()).arg(card->y()).arg(w->width()).arg(w->height())));
      const QString png = QDir::temp().filePath("shortcut_overlay.png");
      QVERIFY(card->grab().save(png));
      const QString failure = uitest::compareWithBaseline(png, "shortcut_overlay");
      if (!failure.isEmpty()) QFAIL(qPrintable(failure));
    }
    QTest::keyClick(w.get(), Qt::Key_Escape);
    QVERIFY(!w->overlayVisible());

    // Display keys: + / - point size, L eye-dome lighting, C colour mode; none touches the labels.
    const auto mappingBefore = s->mapping();
    const float size0 = w->view2()->scene()->actor()->GetProperty()->GetPointSize();
    QTest::keyClick(w.get(), Qt::Key_Plus);
    QCOMPARE(w->view2()->scene()->actor()->GetProperty()->GetPointSize(), size0 + 1);
    QTest::keyClick(w.get(), Qt::Key_Minus);
    QCOMPARE(w->view2()->scene()->actor()->GetProperty()->GetPointSize(), size0);
    QVERIFY(w->view1()->eyeDomeLighting() && w->view2()->eyeDomeLighting());  // on by default
    QTest::keyClick(w.get(), Qt::Key_L);
    QVERIFY(!w->view1()->eyeDomeLighting() && !w->view2()->eyeDomeLighting());
    QTest::keyClick(w.get(), Qt::Key_L);
    QVERIFY(w->view2()->eyeDomeLighting());
    const auto mode0 = w->colorMode();
    QTest::keyClick(w.get(), Qt::Key_C);
    QVERIFY(w->colorMode() != mode0);
    QCOMPARE(s->mapping(), mappingBefore);

    // A click in the table reviews that cluster.
    QTableView* table = w->table();
    const QModelIndex row5 = table->model()->index(5, 1);
    table->setCurrentIndex(row5);
    QCOMPARE(*s->current(), table->model()->data(row5, ui::ClusterTableModel::ClusterIdRole).toInt());
    // With the focus in the table, the studio's keys still win (Space, digits, Backspace).
    table->setFocus();
    const auto atRow5 = *s->current();
    QTest::keyClick(table, Qt::Key_Space);
    QVERIFY(*s->current() != atRow5);
    QTest::keyClick(table, Qt::Key_Backspace);
    QCOMPARE(*s->current(), atRow5);
    QTest::keyClick(table, Qt::Key_5);
    QCOMPARE(s->classOf(atRow5), 5);
  }

  // Coarse to fine in the Groups tab: cut into groups, Ctrl+key names a whole group (undoable),
  // Enter accepts the suggestion, merge two selected groups, split a cluster in the worker (the
  // views then draw the sub-clusters; undo brings the cluster back), the review order selector.
  void groupsTreeNameMergeSplit() {
    const QString sessionPath = sim_.dir + "/groups.session.json";
    QFile::remove(sessionPath);
    auto w = openWindow(sessionPath);
    QVERIFY(w);
    ReviewSession* s = w->session();
    w->groupClusters(4);  // the tree is built in the worker
    QVERIFY(w->busy());
    QVERIFY2(uitest::waitJob(*w), qPrintable(w->lastError()));
    QVERIFY(s->hasTree());
    QCOMPARE(int(s->groups().size()), 4);
    auto* model = w->groupModel();
    QCOMPARE(model->rowCount(), 4);
    int children = 0;
    for (int r = 0; r < 4; ++r) children += std::max(1, model->rowCount(model->index(r, 0)));
    QCOMPARE(children, sim_.k);  // every cluster once in the tree

    // Ctrl+1: every member of the current group gets the class of hotkey 1, in one undoable step.
    const int code = s->schema().ids[std::size_t(s->schema().indexOfHotkey('1'))];
    const std::int32_t g = s->currentGroup();
    const std::vector<std::int32_t> members = s->group(g)->members;
    QTest::keyClick(w.get(), Qt::Key_1, Qt::ControlModifier);
    for (auto m : members) QCOMPARE(s->classOf(m), code);
    QCOMPARE(s->groupClass(g), code);
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier);
    for (auto m : members) QCOMPARE(s->classOf(m), kUnassigned);

    // Enter: the suggestion shown in the tree is what gets assigned.
    const std::int32_t cur = *s->current();
    const Suggestion sug = s->suggestion(cur);
    const bool groupWide = s->group(s->currentGroup())->members.size() > 1 && !s->isGroupOpen(s->currentGroup());
    const Suggestion expected = groupWide ? s->groupSuggestion(s->currentGroup()) : sug;
    QTest::keyClick(w.get(), Qt::Key_Return);
    if (expected.classCode != kUnassigned) QCOMPARE(s->classOf(cur), expected.classCode);
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier);

    // Shift+Enter: every cluster named as suggested, in one step; Ctrl+Z unnames them all.
    std::map<std::int32_t, int> suggested;
    for (const ClusterStats& c : s->clusters().clusters) suggested[c.id] = s->suggestion(c.id).classCode;
    QTest::keyClick(w.get(), Qt::Key_Return, Qt::ShiftModifier);
    for (const auto& [id, code] : suggested) QCOMPARE(s->classOf(id), code);
    QCOMPARE(s->progress().namedClusters, sim_.k);
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(s->progress().namedClusters, 0);

    // Merge the first two groups selected in the tree (M), undo.
    w->groupTree()->selectionModel()->select(model->index(0, 0), QItemSelectionModel::Select | QItemSelectionModel::Rows);
    w->groupTree()->selectionModel()->select(model->index(1, 0), QItemSelectionModel::Select | QItemSelectionModel::Rows);
    QTest::keyClick(w.get(), Qt::Key_M);
    QCOMPARE(int(s->groups().size()), 3);
    QCOMPARE(model->rowCount(), 3);
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(int(s->groups().size()), 4);

    // Split the current cluster in two (S, a worker job): its points now carry the two new ids.
    const std::int32_t big = s->reviewOrder()[0];
    s->setCurrent(big);
    const std::int64_t bigPoints = s->cluster(big)->points;
    QTest::keyClick(w.get(), Qt::Key_S);
    QVERIFY2(uitest::waitJob(*w), qPrintable(w->lastError()));
    QVERIFY(!s->cluster(big));
    QCOMPARE(int(s->clusters().clusters.size()), sim_.k + 1);
    std::map<std::int32_t, std::int64_t> perId;
    for (auto id : w->clusters()->clusterOfPoint) ++perId[id];
    QCOMPARE(perId.count(big), std::size_t(0));
    std::int64_t inParts = 0;
    for (const auto& [id, n] : perId)
      if (id >= sim_.k) inParts += n;
    QCOMPARE(inParts, bigPoints);
    QCOMPARE(w->table()->model()->rowCount(), sim_.k + 1);
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier);
    QVERIFY(s->cluster(big));
    // Undo replays the remaining splits over every point in the worker, not on the GUI thread:
    // the window is busy (export and split wait) until the ids are in.
    QVERIFY(w->busy());
    QVERIFY2(uitest::waitJob(*w), qPrintable(w->lastError()));
    QVERIFY(!w->busy());
    std::int64_t back = 0;
    for (auto id : w->clusters()->clusterOfPoint) back += id == big;
    QCOMPARE(back, bigPoints);
    // Redo puts the split back on top of those drawn: only its points move, at once (as S does).
    // A window resuming the session then draws the split (replayed in the loading worker), point
    // for point as this one does.
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
    QVERIFY(!w->busy());
    const std::vector<std::int32_t> splitIds = w->clusters()->clusterOfPoint;
    QCOMPARE(std::count(splitIds.begin(), splitIds.end(), big), std::ptrdiff_t(0));
    s->save();
    {
      auto resumed = openWindow(sessionPath);
      QVERIFY(resumed);
      QCOMPARE(int(resumed->session()->splits().size()), 1);
      QVERIFY(resumed->clusters()->clusterOfPoint == splitIds);
    }
    activate(*w);  // the keys are application-wide: they go to the active window
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier);
    QVERIFY2(uitest::waitJob(*w), qPrintable(w->lastError()));
    QVERIFY(s->cluster(big));

    // The review order selector.
    auto* combo = w->findChild<QComboBox*>();
    QVERIFY(combo);
    QList<QComboBox*> combos = w->findChildren<QComboBox*>();
    for (QComboBox* c : combos) {
      const int i = c->findText("most unexplained first");
      if (i >= 0) c->setCurrentIndex(i);
    }
    QCOMPARE(int(s->reviewOrderKind()), int(ReviewOrder::MostUnexplainedFirst));

    // Alt + a class key: one named cluster keeps its class, every other takes the key's; one undo.
    const std::int32_t first = s->reviewOrder()[0];
    const int code2 = s->schema().ids[std::size_t(s->schema().indexOfHotkey('2'))];
    s->assign(first, code2);
    QTest::keyClick(w.get(), Qt::Key_1, Qt::AltModifier);
    for (const auto& c : s->clusters().clusters) QCOMPARE(s->classOf(c.id), c.id == first ? code2 : code);
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier);
    for (const auto& c : s->clusters().clusters) QCOMPARE(s->classOf(c.id), c.id == first ? code2 : kUnassigned);
  }

  // Ctrl+R on clusters no model made (k-means): a message in the studio's words (no --model
  // here), the first session left current, and no empty Training panel left behind.
  void refineWithoutAModelSaysWhatToDo() {
    const QString sessionPath = sim_.dir + "/refine-kmeans.session.json";
    QFile::remove(sessionPath);
    auto w = openWindow(sessionPath);
    QVERIFY(w);
    ReviewSession* before = w->session();
    before->assign(before->reviewOrder()[0], before->schema().ids[0]);
    QTest::keyClick(w.get(), Qt::Key_R, Qt::ControlModifier);
    QVERIFY(uitest::waitJobFailed(*w));
    QVERIFY2(w->lastError().contains("Ctrl+T") && !w->lastError().contains("--model"), qPrintable(w->lastError()));
    QCOMPARE(w->session(), before);
    auto* training = w->findChild<QDockWidget*>("training");
    QVERIFY(training);
    QVERIFY(!training->isVisible());
  }

  // The Groups box starts at "from the data": the tree chooses the cut, and says how many.
  void groupsFromTheDataByDefault() {
    const QString sessionPath = sim_.dir + "/groups-data.session.json";
    QFile::remove(sessionPath);
    auto w = openWindow(sessionPath);
    QVERIFY(w);
    QPushButton* group = nullptr;
    for (QPushButton* b : w->findChildren<QPushButton*>())
      if (b->text() == "Group") group = b;
    QVERIFY(group);
    group->click();
    QVERIFY2(uitest::waitJob(*w), qPrintable(w->lastError()));  // the tree is built in the worker
    ReviewSession* s = w->session();
    QVERIFY(s->hasTree());
    const int chosen = int(s->groups().size());
    QVERIFY2(chosen > 1 && chosen < sim_.k, qPrintable(QString("%1 groups of %2 clusters").arg(chosen).arg(sim_.k)));
    QCOMPARE(w->groupModel()->rowCount(), chosen);

    // A rendering test of the tree view as the analyst sees it: the first group opened (its
    // members indented under it), sizes, classes and suggestions, against a baseline PNG.
    QTreeView* tree = w->groupTree();
    tree->expand(w->groupModel()->index(0, 0));
    tree->scrollToTop();
    QTest::qWait(50);
    const QString png = sim_.dir + "/group_tree.png";
    QVERIFY(tree->grab().save(png));
    const QString failure = uitest::compareWithBaseline(png, "group_tree");
    if (!failure.isEmpty()) QFAIL(qPrintable(failure));
  }

  void schemaDialogAddsAClassWithItsKey() {
    const QString sessionPath = sim_.dir + "/schema.session.json";
    QFile::remove(sessionPath);
    auto w = openWindow(sessionPath);
    QVERIFY(w);
    ReviewSession* s = w->session();
    ui::SchemaDialog dlg(s->schema());
    QPushButton* add = nullptr;
    for (auto* b : dlg.findChildren<QPushButton*>())
      if (b->text() == "Add class") add = b;
    QVERIFY(add);
    add->click();
    const ClassSchema edited = dlg.schema();
    QCOMPARE(edited.size(), 8);
    QCOMPARE(edited.hotkey(7), '7');
    QVERIFY(w->applySchema(edited));
    const auto cur = *s->current();
    QTest::keyClick(w.get(), Qt::Key_7);  // the new class's key works at once
    QCOMPARE(s->classOf(cur), 7);
    // Dropping a class in use is refused, the session keeps its classes.
    QVERIFY(!w->applySchema(ClassSchema::urb3dcd()));
    QCOMPARE(s->schema().size(), 8);
    QVERIFY(!w->lastError().isEmpty());
  }

  void vtkKeysDoNothingInsideTheViews() {
    const QString sessionPath = sim_.dir + "/vtkkeys.session.json";
    QFile::remove(sessionPath);
    auto w = openWindow(sessionPath);
    QVERIFY(w);
    ReviewSession* s = w->session();
    ui::CloudView* v = w->view2();
    v->setFocus();
    QApplication::processEvents();
    vtkActor* actor = v->scene()->actor();
    const int rep = actor->GetProperty()->GetRepresentation();
    const auto before = *s->current();
    // VTK's defaults: e/q exit, w wireframe, 3 stereo, p pick, r reset, j/t styles. Its s (surface)
    // and l are studio keys now (S splits the cluster, L toggles eye-dome lighting): left out here.
    for (char c : {'e', 'q', 'w', 'j', 't', 'r'}) {
      QTest::keyClick(v, c);
      QApplication::processEvents();
    }
    QVERIFY(w->isVisible());
    QCOMPARE(actor->GetProperty()->GetRepresentation(), rep);
    QCOMPARE(actor->GetProperty()->GetRepresentation(), VTK_POINTS);
    QVERIFY(!v->renderWindow()->GetStereoRender());
    QCOMPARE(*s->current(), before);  // none of these is a studio key
    // Studio keys win inside the view: '3' names the cluster (and is not stereo), N / P move.
    QTest::keyClick(v, '3');
    QCOMPARE(s->classOf(before), 3);
    QVERIFY(!v->renderWindow()->GetStereoRender());
    QVERIFY(*s->current() != before);
    QTest::keyClick(v, 'p');
    QCOMPARE(*s->current(), before);
    QTest::keyClick(v, Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(s->classOf(before), kUnassigned);
    QVERIFY(w->isVisible());
    QCOMPARE(actor->GetProperty()->GetRepresentation(), VTK_POINTS);
  }

  // --register: epoch 2 raised 0.4 m (a datum shift) reads as 0.4 m of height change everywhere;
  // registered (vertical) on opening, the median is back near 0, the session remembers the
  // method, and resuming the session in a window without --register registers again.
  void registerOnOpenAndResume() {
    PointCloud raised = readCloud(sim_.epoch2.toStdString());
    float* p = raised.positions();
    for (std::size_t i = 0; i < raised.size(); ++i) p[3 * i + 2] += 0.4f;
    const QString raisedPath = sim_.dir + "/raised_epoch2.las";
    writeCloud(raised, raisedPath.toStdString());
    auto medianChange = [](const std::vector<float>& v) {
      std::vector<float> f;
      for (float x : v)
        if (std::isfinite(x)) f.push_back(x);
      std::nth_element(f.begin(), f.begin() + f.size() / 2, f.end());
      return f[f.size() / 2];
    };
    const QString sessionPath = sim_.dir + "/registered.session.json";
    QFile::remove(sessionPath);
    {
      StudioWindow w;
      w.setDialogsEnabled(false);
      w.open(sim_.epoch1, raisedPath, sim_.clusters, sessionPath);
      QVERIFY2(uitest::waitJob(w), qPrintable(w.lastError()));
      QVERIFY(w.pair()->registration.empty());
      QVERIFY(std::abs(medianChange(w.pair()->heightChange2) - 0.4f) < 0.05f);
    }
    QFile::remove(sessionPath);
    {
      StudioWindow w;
      w.setDialogsEnabled(false);
      w.setRegistration("vertical");
      w.open(sim_.epoch1, raisedPath, sim_.clusters, sessionPath);
      QVERIFY2(uitest::waitJob(w), qPrintable(w.lastError()));
      QCOMPARE(QString::fromStdString(w.pair()->registration), QString("vertical"));
      QVERIFY(QString::fromStdString(w.pair()->registrationSummary).startsWith("registration (vertical): translation"));
      QVERIFY(std::abs(medianChange(w.pair()->heightChange2)) < 0.05f);
      QCOMPARE(QString::fromStdString(w.session()->inputs().registration), QString("vertical"));
    }
    StudioWindow again;
    again.setDialogsEnabled(false);
    again.openSession(sessionPath);
    QVERIFY2(uitest::waitJob(again), qPrintable(again.lastError()));
    QCOMPARE(QString::fromStdString(again.pair()->registration), QString("vertical"));
    QVERIFY(std::abs(medianChange(again.pair()->heightChange2)) < 0.05f);
  }

  void exportReadBackAndResume() {
    const QString sessionPath = sim_.dir + "/export.session.json";
    QFile::remove(sessionPath);
    std::map<std::int32_t, int> named;
    {
      auto w = openWindow(sessionPath);
      QVERIFY(w);
      ReviewSession* s = w->session();
      // Unnamed clusters block the export: nothing is written.
      const QString las = sim_.dir + "/export.change_map.las";
      ui::ExportRequest r;
      r.lasPath = las;
      r.snapshots = true;
      r.allowUnassigned = false;
      r.scoreAgainstTruth = true;
      w->startExport(r);
      QVERIFY(uitest::waitJobFailed(*w));
      QVERIFY(!QFile::exists(las));
      QVERIFY(!w->lastError().isEmpty());
      // Name every cluster from the keyboard: cycle through the digits 0..6.
      const auto order = s->reviewOrder();
      for (std::size_t i = 0; i < order.size(); ++i) {
        const int key = Qt::Key_0 + int(i % 7);
        QTest::keyClick(w.get(), Qt::Key(key));
        named[order[i]] = int(i % 7);
      }
      QVERIFY(w->progressLine().startsWith("12 / 12 clusters named, 100 % of points"));
      w->startExport(r);
      QVERIFY2(uitest::waitJob(*w), qPrintable(w->lastError()));
      QVERIFY(QFile::exists(las));
      QVERIFY(QFile::exists(sim_.dir + "/export.change_map.epoch1.png"));
      QVERIFY(QFile::exists(sim_.dir + "/export.change_map.epoch2.png"));
      QVERIFY(QFile::exists(sim_.dir + "/export.change_map.mapping.json"));
      // The report scores the analyst's mapping against the simulated truth (label_ch).
      QFile report(sim_.dir + "/export.change_map.report.json");
      QVERIFY(report.open(QIODevice::ReadOnly));
      const nlohmann::json rep = nlohmann::json::parse(report.readAll().toStdString());
      QVERIFY(rep.contains("evaluation"));
      // Read the LAS back: every point's change_class is its cluster's class.
      const PointCloud out = readCloud(las.toStdString());
      QCOMPARE(out.size(), sim_.points2);
      const auto cls = integerValues(out, "change_class");
      const auto ids = w->clusters()->clusterOfPoint;
      std::size_t wrong = 0;
      for (std::size_t i = 0; i < out.size(); ++i) wrong += cls[i] != named[ids[i]];
      QCOMPARE(wrong, std::size_t(0));
      // Go back one cluster before the window dies: the cursor is part of the session.
      QTest::keyClick(w.get(), Qt::Key_P);
    }
    // Resume from the session file alone (dc3dcd-studio --session FILE): it names the pair and the
    // clusters; every decision, the cursor and the undo history come back.
    auto w = std::make_unique<StudioWindow>();
    w->setDialogsEnabled(false);
    w->show();
    activate(*w);
    w->openSession(sessionPath);
    QVERIFY2(uitest::waitJob(*w), qPrintable(w->lastError()));
    ReviewSession* s = w->session();
    for (const auto& [id, code] : named) QCOMPARE(s->classOf(id), code);
    QCOMPARE(*s->current(), s->reviewOrder()[s->reviewOrder().size() - 2]);
    QVERIFY(s->canUndo());
    QTest::keyClick(w.get(), Qt::Key_Z, Qt::ControlModifier);  // the undo history came back too
    QCOMPARE(s->classOf(s->reviewOrder().back()), kUnassigned);

    // The same session on clusters that changed (clustered again): refused, the file untouched.
    const QString other = sim_.dir + "/km_other.txt";
    {
      auto ids = w->clusters()->clusterOfPoint;
      for (std::size_t i = 0; i < ids.size(); i += 10) ids[i] = ids[(i + 1) % ids.size()];
      writePerPointValues(other.toStdString(), ids);
    }
    QFile sessionFile(sessionPath);
    QVERIFY(sessionFile.open(QIODevice::ReadOnly));
    const QByteArray before = sessionFile.readAll();
    sessionFile.close();
    auto w2 = std::make_unique<StudioWindow>();
    w2->setDialogsEnabled(false);
    w2->show();
    w2->open(sim_.epoch1, sim_.epoch2, other, sessionPath);
    QVERIFY(uitest::waitJobFailed(*w2));
    QVERIFY2(w2->lastError().contains("clustered again"), qPrintable(w2->lastError()));
    QVERIFY(!w2->session());
    QVERIFY(sessionFile.open(QIODevice::ReadOnly));
    QCOMPARE(sessionFile.readAll(), before);
  }

  void badFileIsAMessageNotACrash() {
    auto w = std::make_unique<StudioWindow>();
    w->setDialogsEnabled(false);
    w->show();
    const QString bad = sim_.dir + "/broken.las";
    QFile f(bad);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write("LASF this is not a LAS file at all");
    f.close();
    w->open(bad, sim_.epoch2, sim_.clusters, sim_.dir + "/bad.session.json");
    QVERIFY(uitest::waitJobFailed(*w));
    QVERIFY(w->lastError().contains("broken.las"));
    QVERIFY(!w->session());
    QVERIFY(w->isVisible());
    // Clusters of the wrong length: a message naming the file.
    const QString shortIds = sim_.dir + "/short.txt";
    QFile g(shortIds);
    QVERIFY(g.open(QIODevice::WriteOnly));
    g.write("1\n2\n3\n");
    g.close();
    w->open(sim_.epoch1, sim_.epoch2, shortIds, sim_.dir + "/short.session.json");
    QVERIFY(uitest::waitJobFailed(*w));
    QVERIFY(w->lastError().contains("short.txt"));
  }

  void kmeansInTheWorkerKeepsTheGuiResponsive() {
    auto w = std::make_unique<StudioWindow>();
    w->setDialogsEnabled(false);
    w->show();
    w->open(sim_.epoch1, sim_.epoch2);
    QVERIFY(uitest::waitJob(*w));
    QVERIFY(!w->session());
    // Heartbeat: the longest gap between two 5 ms ticks while k-means runs in the worker (until
    // its result reaches the GUI thread), and apart the GUI-thread time to install the result.
    QElapsedTimer clock;
    qint64 last = 0, worst = 0, arrived = -1;
    int ticks = 0, ticksWhileRunning = 0;
    QTimer heart;
    heart.setInterval(5);
    QObject::connect(&heart, &QTimer::timeout, [&] {
      const qint64 now = clock.elapsed();
      if (arrived < 0) {
        worst = std::max(worst, now - last);
        ++ticksWhileRunning;
      }
      last = now;
      ++ticks;
    });
    QObject::connect(w.get(), &StudioWindow::jobResultArrived, [&] {
      arrived = clock.elapsed();
      worst = std::max(worst, arrived - last);
    });
    clock.start();
    heart.start();
    w->runKMeans(10, 3);
    QVERIFY(w->busy());
    QVERIFY2(uitest::waitJob(*w), qPrintable(w->lastError()));
    heart.stop();
    qInfo("k-means K=10 in the worker: %lld ms, %d heartbeats, longest event-loop stall while it ran %lld ms; "
          "installing the result on the GUI thread (table, colours, both views drawn) %.0f ms",
          (long long)arrived, ticks, (long long)worst, w->lastApplyMs());
    QVERIFY(w->session());
    QCOMPARE(int(w->session()->reviewOrder().size()), 10);
    // The event loop turned while k-means ran: the job is off the GUI thread. How long it may stall
    // is a speed target of bench_studio, not of this test (a loaded CI machine decides the ms).
    QVERIFY2(ticksWhileRunning >= 1, qPrintable(QString("no heartbeat in %1 ms of k-means").arg(arrived)));
    // Cancel: a second run stopped at once leaves the first session in place.
    ReviewSession* before = w->session();
    w->runKMeans(11, 4);
    w->cancelJob();
    QVERIFY(uitest::waitJobFailed(*w));
    QCOMPARE(w->session(), before);
  }

  // Figures for a bigger pair, only when asked: DC3DCD_UI_BENCH_SIZE=700 (metres of simulated
  // tile; 1000 m is ~5-6 M points per epoch). Load time, key -> next cluster drawn, frames per
  // second while the shared camera orbits (both views drawn per frame).
  void benchmarkBigPair() {
    const QByteArray size = qgetenv("DC3DCD_UI_BENCH_SIZE");
    if (size.isEmpty()) QSKIP("set DC3DCD_UI_BENCH_SIZE=<metres> to measure a bigger pair");
    QElapsedTimer t;
    t.start();
    const uitest::SimPair big = uitest::makeSimPair(size.toDouble(), 50);
    qInfo("simulated %s m tile + k-means K=50: %.1f s, %zu epoch-2 points", size.constData(), t.elapsed() / 1000.0, big.points2);
    auto w = std::make_unique<StudioWindow>();
    w->setDialogsEnabled(false);
    w->resize(1500, 900);
    w->show();
    activate(*w);
    auto rssMb = [] {
      QFile f("/proc/self/status");
      if (!f.open(QIODevice::ReadOnly)) return 0.0;
      for (const QByteArray& line : f.readAll().split('\n'))
        if (line.startsWith("VmRSS:")) return line.mid(6).trimmed().split(' ').at(0).toDouble() / 1024.0;
      return 0.0;
    };
    const double rss0 = rssMb();
    t.restart();
    w->open(big.epoch1, big.epoch2, big.clusters, big.dir + "/bench.session.json");
    QVERIFY2(uitest::waitJob(*w, 600000), qPrintable(w->lastError()));
    const std::size_t both = w->pair()->pair->epoch1().size() + w->pair()->pair->epoch2().size();
    qInfo("memory: +%.0f MB resident for %zu points of both epochs: %.0f bytes per point (clouds, VTK arrays, GPU copies in llvmpipe)",
          rssMb() - rss0, both, (rssMb() - rss0) * 1024 * 1024 / double(both));
    qInfo("open (read both LAS, height change, cluster statistics, views): %.2f s (GUI-thread part %.0f ms)",
          t.elapsed() / 1000.0, w->lastApplyMs());
    double sum = 0, worst = 0;
    for (int i = 0; i < 10; ++i) {
      QTest::keyClick(w.get(), i % 2 ? Qt::Key_N : Qt::Key_1);
      sum += w->lastRedrawMs();
      worst = std::max(worst, w->lastRedrawMs());
    }
    qInfo("key -> next cluster drawn (both views, previews of <= 50 k points): mean %.0f ms, worst %.0f ms over 10 keys",
          sum / 10, worst);
    QTest::qWait(400);  // the full clouds follow once the keys pause
    t.restart();
    w->view1()->renderNow();
    w->view2()->renderNow();
    qInfo("one full redraw of both views: %lld ms", (long long)t.elapsed());
    vtkCamera* cam = w->view1()->renderer()->GetActiveCamera();
    t.restart();
    const int frames = 10;
    for (int i = 0; i < frames; ++i) {
      cam->Azimuth(3);
      w->view1()->renderNow();
      w->view2()->renderNow();
    }
    qInfo("orbiting, full clouds: %.2f frames per second (both views per frame)", frames / (t.elapsed() / 1000.0));
    w->view1()->setPreview(true);
    w->view2()->setPreview(true);
    t.restart();
    for (int i = 0; i < frames; ++i) {
      cam->Azimuth(3);
      w->view1()->renderNow();
      w->view2()->renderNow();
    }
    qInfo("orbiting, previews (what a mouse drag draws): %.1f frames per second", frames / (t.elapsed() / 1000.0));
  }
};

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setOrganizationName("dc3dcd-tests");
  StudioTest t;
  return QTest::qExec(&t, argc, argv);
}

#include "ui_studio.moc"
