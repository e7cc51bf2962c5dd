// Review > Edit classes…: the class schema of the session as a table (id, name, colour, hotkey,
// LAS code), with Add. The result goes to ReviewSession::setSchema, which refuses to drop a code
// the mapping or the history uses.
#pragma once

#include <QDialog>

#include "eval/class_schema.h"

class QTableWidget;

namespace dc3dcd::ui {

class SchemaDialog : public QDialog {
  Q_OBJECT
 public:
  explicit SchemaDialog(const ClassSchema& schema, QWidget* parent = nullptr);
  // The edited schema; throws Error (from ClassSchema::fromJson) when a row is invalid.
  ClassSchema schema() const;

 private:
  void addRow(int id, const QString& name, const QString& colour, const QString& hotkey, int lasCode);
  QTableWidget* table_;
  std::string name_;
};

}  // namespace dc3dcd::ui
