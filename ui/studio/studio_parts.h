// Small helpers the StudioWindow's parts share (studio_*.cpp); not for use outside ui/studio.
#pragma once

#include <QKeySequence>
#include <QList>
#include <QString>
#include <vector>

#include "eval/class_schema.h"
#include "render/point_colors.h"

class QAction;

namespace dc3dcd::ui {

// "dir/name" of "dir/name.ext" (the export's sibling files).
QString baseOf(const QString& path);
// Sets the action's shortcuts (application-wide) and puts them in its tooltip.
void bindKeys(QAction* a, const QList<QKeySequence>& keys);
// The schema's classes as the renderer's styles (code, name, colour).
std::vector<render::ClassStyle> stylesOf(const ClassSchema& schema);

}  // namespace dc3dcd::ui
