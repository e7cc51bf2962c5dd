#include "studio/schema_dialog.h"

#include <QColorDialog>
#include <QDialogButtonBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QTableWidget>
#include <QVBoxLayout>
#include <nlohmann/json.hpp>

namespace dc3dcd::ui {

SchemaDialog::SchemaDialog(const ClassSchema& schema, QWidget* parent) : QDialog(parent), name_(schema.name) {
  setWindowTitle("Classes of this session");
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(new QLabel("Name, colour (double-click), hotkey (one key) and LAS code of each change class.\n"
                               "A class the mapping uses cannot be removed."));
  table_ = new QTableWidget(0, 5);
  table_->setHorizontalHeaderLabels({"Id", "Name", "Colour", "Hotkey", "LAS code"});
  table_->horizontalHeader()->setSectionResizeMode(1, QHeaderView::Stretch);
  table_->verticalHeader()->hide();
  table_->setMinimumWidth(520);
  layout->addWidget(table_);
  for (int c = 0; c < schema.size(); ++c) {
    const char h = schema.hotkey(c);
    addRow(schema.ids[std::size_t(c)], QString::fromStdString(schema.names[std::size_t(c)]),
           QString::fromStdString(schema.colour(c)), h ? QString(QChar(h)) : QString(), schema.lasCode(c));
  }
  connect(table_, &QTableWidget::cellDoubleClicked, this, [this](int row, int col) {
    if (col != 2) return;
    QTableWidgetItem* it = table_->item(row, 2);
    const QColor c = QColorDialog::getColor(QColor(it->text()), this, "Class colour");
    if (c.isValid()) {
      it->setText(c.name());
      it->setBackground(c);
    }
  });
  auto* row = new QHBoxLayout;
  auto* add = new QPushButton("Add class");
  auto* remove = new QPushButton("Remove selected");
  row->addWidget(add);
  row->addWidget(remove);
  row->addStretch(1);
  layout->addLayout(row);
  connect(add, &QPushButton::clicked, this, [this] {
    int maxId = -1;
    for (int r = 0; r < table_->rowCount(); ++r) maxId = std::max(maxId, table_->item(r, 0)->text().toInt());
    const int id = maxId + 1;
    addRow(id, QString("Class %1").arg(id), "#c080ff", id < 10 ? QString::number(id) : QString(), std::min(255, 64 + id));
  });
  connect(remove, &QPushButton::clicked, this, [this] {
    const int r = table_->currentRow();
    if (r >= 0) table_->removeRow(r);
  });
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel);
  connect(buttons, &QDialogButtonBox::accepted, this, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
  layout->addWidget(buttons);
}

void SchemaDialog::addRow(int id, const QString& name, const QString& colour, const QString& hotkey, int lasCode) {
  const int r = table_->rowCount();
  table_->insertRow(r);
  auto* idItem = new QTableWidgetItem(QString::number(id));
  idItem->setFlags(idItem->flags() & ~Qt::ItemIsEditable);
  table_->setItem(r, 0, idItem);
  table_->setItem(r, 1, new QTableWidgetItem(name));
  auto* col = new QTableWidgetItem(colour);
  col->setFlags(col->flags() & ~Qt::ItemIsEditable);
  col->setBackground(QColor(colour));
  table_->setItem(r, 2, col);
  table_->setItem(r, 3, new QTableWidgetItem(hotkey));
  table_->setItem(r, 4, new QTableWidgetItem(QString::number(lasCode)));
}

ClassSchema SchemaDialog::schema() const {
  nlohmann::json classes = nlohmann::json::array();
  for (int r = 0; r < table_->rowCount(); ++r) {
    nlohmann::json c = {{"id", table_->item(r, 0)->text().toInt()},
                        {"name", table_->item(r, 1)->text().trimmed().toStdString()},
                        {"colour", table_->item(r, 2)->text().toStdString()},
                        {"las_code", table_->item(r, 4)->text().toInt()}};
    const QString h = table_->item(r, 3)->text().trimmed();
    if (!h.isEmpty()) c["hotkey"] = h.toStdString();
    classes.push_back(c);
  }
  return ClassSchema::fromJson({{"name", name_}, {"classes", classes}}, "the class table");
}

}  // namespace dc3dcd::ui
