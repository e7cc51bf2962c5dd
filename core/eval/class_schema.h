// The change classes an evaluation scores against (reference-method.md §1.2): names and the label
// ids found in ground-truth files, in a fixed order. The class at index 0 is the "no change"
// class that mIoU_ch leaves out. Built-ins "urb3dcd" (7 classes, the paper's names) and "ahn" (4);
// user-defined schemas come from JSON: {"name": "...", "classes": [{"id": 0, "name": "..."}, ...]}.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace dc3dcd {

struct ClassSchema {
  std::string name;
  std::vector<int> ids;            // label value in files, per class index
  std::vector<std::string> names;  // display name, per class index

  int size() const { return int(ids.size()); }
  // Class index of a label id, or -1.
  int indexOf(int id) const;
  // "0..6" or "0, 2, 5" — for error messages.
  std::string idList() const;

  static ClassSchema urb3dcd();
  static ClassSchema ahn();
  // A built-in by name ("urb3dcd", "ahn"); throws Error listing the known names.
  static ClassSchema builtin(const std::string& name);
  // Throws Error naming the field (and `source`, e.g. a file path) on a malformed schema: missing
  // or duplicate ids, negative ids, empty names, no classes.
  static ClassSchema fromJson(const nlohmann::json& j, const std::string& source = "class schema");
  static ClassSchema fromJsonFile(const std::string& path);
  // A built-in name, or else a path to a JSON schema file (the CLI's --classes).
  static ClassSchema load(const std::string& nameOrPath);
  nlohmann::json toJson() const;
};

}  // namespace dc3dcd
