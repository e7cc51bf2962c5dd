#include "studio/studio_parts.h"

#include <QAction>
#include <QColor>
#include <QDir>
#include <QFileInfo>
#include <QStringList>

namespace dc3dcd::ui {

namespace {
QString keyText(const QKeySequence& k) { return k.toString(QKeySequence::NativeText); }
}  // namespace

QString baseOf(const QString& path) {
  const QFileInfo fi(path);
  return fi.dir().filePath(fi.completeBaseName());
}

void bindKeys(QAction* a, const QList<QKeySequence>& keys) {
  a->setShortcuts(keys);
  a->setShortcutContext(Qt::ApplicationShortcut);
  QStringList names;
  for (const auto& k : keys) names << keyText(k);
  a->setToolTip(QString("%1  (%2)").arg(a->text().remove('&'), names.join(", ")));
}

std::vector<render::ClassStyle> stylesOf(const ClassSchema& schema) {
  std::vector<render::ClassStyle> out;
  for (int c = 0; c < schema.size(); ++c) {
    const QColor col(QString::fromStdString(schema.colour(c)));
    out.push_back({schema.ids[std::size_t(c)], schema.names[std::size_t(c)],
                   {std::uint8_t(col.red()), std::uint8_t(col.green()), std::uint8_t(col.blue())}});
  }
  return out;
}

}  // namespace dc3dcd::ui
