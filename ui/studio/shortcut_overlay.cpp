#include "studio/shortcut_overlay.h"

#include <QLabel>
#include <algorithm>
#include <QVBoxLayout>

namespace dc3dcd::ui {

ShortcutOverlay::ShortcutOverlay(QWidget* parent) : QWidget(parent) {
  setAttribute(Qt::WA_StyledBackground, true);
  setStyleSheet("background-color: rgba(15, 17, 22, 225); color: #eee; border-radius: 10px;");
  auto* l = new QVBoxLayout(this);
  label_ = new QLabel(this);
  label_->setTextFormat(Qt::RichText);
  label_->setStyleSheet("background: transparent; font-size: 13px;");
  l->addWidget(label_);
  hide();
}

void ShortcutOverlay::centreInParent() {
  const QWidget* p = parentWidget();
  move(std::max(0, (p->width() - width()) / 2), std::max(0, (p->height() - height()) / 2));
}

void ShortcutOverlay::setSchema(const ClassSchema& schema) {
  QString classes;
  for (int c = 0; c < schema.size(); ++c) {
    const char h = schema.hotkey(c);
    classes += QString("<tr><td><b>%1</b></td><td><span style='color:%2'>■</span> %3</td></tr>")
                   .arg(h ? QString(QChar(h)) : QString("—"), QString::fromStdString(schema.colour(c)),
                        QString::fromStdString(schema.names[std::size_t(c)]).toHtmlEscaped());
  }
  // Two columns (naming and review | view and files): the card stays within a laptop window.
  const QString review =
      "<table cellspacing=5>"
      "<tr><td colspan=2><i>Name the current cluster, then go to the next one:</i></td></tr>" + classes +
      "<tr><td><b>N</b>, <b>Space</b></td><td>next cluster</td></tr>"
      "<tr><td><b>P</b>, <b>Backspace</b></td><td>previous cluster</td></tr>"
      "<tr><td><b>Shift+N</b></td><td>next unnamed cluster</td></tr>"
      "<tr><td><b>U</b></td><td>unassign the current cluster</td></tr>"
      "<tr><td><b>Ctrl+Z</b> / <b>Ctrl+Shift+Z</b></td><td>undo / redo (every label action)</td></tr></table>";
  const QString more =
      "<table cellspacing=5>"
      "<tr><td><b>Ctrl</b>+class key</td><td>name every cluster of the current group</td></tr>"
      "<tr><td><b>Alt</b>+class key</td><td>name every cluster still unnamed</td></tr>"
      "<tr><td><b>Enter</b> / <b>Shift+Enter</b></td><td>accept the suggestion / every suggestion</td></tr>"
      "<tr><td><b>O</b> / <b>S</b> / <b>M</b></td><td>open group / split cluster / merge groups</td></tr>"
      "<tr><td><b>F</b> / <b>C</b></td><td>frame the cluster / next colour mode</td></tr>"
      "<tr><td><b>+</b> / <b>-</b> / <b>L</b></td><td>point size / eye-dome lighting</td></tr>"
      "<tr><td><b>Ctrl+S</b> / <b>Ctrl+E</b></td><td>save (also after every action) / export</td></tr>"
      "<tr><td><b>Ctrl+R</b></td><td>refine from my names (a second session)</td></tr>"
      "<tr><td><b>Ctrl+O</b></td><td>open two epochs</td></tr>"
      "<tr><td><b>?</b>, <b>F1</b>, <b>Esc</b></td><td>show / hide this card</td></tr></table>";
  label_->setText("<h3>Keyboard (works wherever the focus is)</h3><table><tr><td valign=top>" + review +
                  "</td><td width=24></td><td valign=top>" + more + "</td></tr></table>"
                  "<p><i>Mouse: left drag orbit (Z up), middle / Shift+left pan, wheel / right drag zoom. "
                  "Both views share one camera.</i></p>");
  adjustSize();
}

}  // namespace dc3dcd::ui
