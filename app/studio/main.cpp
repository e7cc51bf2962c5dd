// dc3dcd-studio [E1 E2] [--clusters CLUSTERS] [--session FILE] [--schema urb3dcd|ahn|FILE.json] [--register [M]]
// --version and --help print and exit before any window (no display needed).
#include <QApplication>
#include <QCommandLineParser>
#include <QSurfaceFormat>
#include <QTimer>
#include <QVTKOpenGLNativeWidget.h>
#include <cstdio>
#include <cstring>

#include "common/error.h"
#include "compute/compute_threads.h"
#include "eval/class_schema.h"
#include "registration/epoch_registration.h"
#include "studio/studio_window.h"

namespace {

const char* kUsage =
    "Usage: dc3dcd-studio [E1 E2] [--clusters CLUSTERS] [--session FILE] [--schema urb3dcd|ahn|FILE.json]\n"
    "                     [--register [vertical|icp|gicp]]\n"
    "\n"
    "The desktop tool of dc3dcd: open two epochs and their pseudo-clusters, name each cluster from\n"
    "the keyboard in two linked 3-D views, export the change map (LAS with change_class).\n"
    "\n"
    "  E1 E2                 the two epochs (LAS, PLY, XYZ/TXT/CSV)\n"
    "  --clusters CLUSTERS   a cloud with cluster_id (dc3dcd baseline/predict -o) or one id per line\n"
    "  --session FILE        the review session (JSON; default beside epoch 2 when that folder is\n"
    "                        writable and $DC3DCD_WORK_DIR unset, else in $DC3DCD_WORK_DIR or\n"
    "                        ~/.local/share/dc3dcd/work); resumed when it exists,\n"
    "                        alone it reopens the pair and clusters it names\n"
    "  --schema NAME|FILE    class schema of a new session: urb3dcd (default), ahn, or a JSON file\n"
    "  --register [METHOD]   align epoch 2 on epoch 1 first, as dc3dcd register --method METHOD\n"
    "                        (vertical: median ground dz; icp, gicp: rigid; bare: gicp); a\n"
    "                        resumed session registers as it was made\n"
    "  --version             print the version and exit\n"
    "  -h, --help            print this help and exit\n"
    "\n"
    "Keys: digit = class + next, N/Space next, P/Backspace previous, U unassign, Ctrl+Z/Ctrl+Shift+Z\n"
    "undo/redo, F frame, C colour mode, Ctrl+S save, Ctrl+E export, ? all shortcuts.\n";

}  // namespace

int main(int argc, char** argv) {
  dc3dcd::useSleepingOpenMpWaits(argv);  // before Qt sees argv; idle OpenMP threads sleep
  // --version / --help before QApplication: no display needed.
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--version")) {
      std::printf("dc3dcd-studio %s\n", DC3DCD_VERSION);
      return 0;
    }
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::fputs(kUsage, stdout);
      return 0;
    }
  }
  QStringList positional;
  QString clusters, session, schemaName = "urb3dcd", registration;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](QString& out) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "dc3dcd-studio: %s needs a value\n%s", a.c_str(), kUsage);
        std::exit(2);
      }
      out = QString::fromLocal8Bit(argv[++i]);
    };
    if (a == "--clusters") value(clusters);
    else if (a == "--session") value(session);
    else if (a == "--schema") value(schemaName);
    else if (a == "--register")  // --register [METHOD], as on the command line
      registration = QString::fromStdString(i + 1 < argc && dc3dcd::isRegisterMethodWord(argv[i + 1])
                                                ? std::string(argv[++i])
                                                : dc3dcd::registrationMethodName(dc3dcd::defaultRegistrationMethod()));
    else if (a.rfind("--", 0) == 0 && a.find('=') != std::string::npos) {
      const std::string k = a.substr(0, a.find('=')), v = a.substr(a.find('=') + 1);
      if (k == "--clusters") clusters = QString::fromStdString(v);
      else if (k == "--session") session = QString::fromStdString(v);
      else if (k == "--schema") schemaName = QString::fromStdString(v);
      else if (k == "--register") registration = QString::fromStdString(v);
      else {
        std::fprintf(stderr, "dc3dcd-studio: unknown option %s\n", a.c_str());
        return 2;
      }
    } else if (a.rfind("-", 0) == 0 && a.size() > 1 && a[1] == '-') {
      std::fprintf(stderr, "dc3dcd-studio: unknown option %s\n", a.c_str());
      return 2;
    } else {
      positional << QString::fromLocal8Bit(argv[i]);
    }
  }
  if (positional.size() != 0 && positional.size() != 2) {
    std::fprintf(stderr, "dc3dcd-studio: give two epochs (E1 E2) or none\n");
    return 2;
  }
  if (!registration.isEmpty()) {
    try {
      dc3dcd::parseRegistrationMethod(registration.toStdString(), "--register");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "dc3dcd-studio: %s\n", e.what());
      return 2;
    }
  }
  dc3dcd::ClassSchema schema;
  try {
    schema = dc3dcd::ClassSchema::load(schemaName.toStdString());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dc3dcd-studio: %s\n", e.what());
    return 1;
  }

  dc3dcd::setComputeThreads(0);  // every core, single-threaded BLAS inside (k-means, statistics)
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setApplicationName("studio");
  QApplication::setOrganizationName("dc3dcd");
  QApplication::setApplicationVersion(DC3DCD_VERSION);
  dc3dcd::ui::StudioWindow window;
  window.setSchema(schema);
  window.setRegistration(registration.toStdString());
  window.show();
  window.activateWindow();
  QTimer::singleShot(0, &window, [&] {
    if (positional.size() == 2) window.open(positional[0], positional[1], clusters, session);
    else if (!session.isEmpty()) window.openSession(session);
  });
  return app.exec();
}
