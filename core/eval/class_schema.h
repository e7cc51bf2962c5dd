// The change classes an evaluation scores against (reference-method.md §1.2): names and the label
// ids found in ground-truth files, in a fixed order. The class at index 0 is the "no change"
// class that mIoU_ch leaves out. Built-ins "urb3dcd" (7 classes, the paper's names) and "ahn" (4);
// user-defined schemas come from JSON: {"name": "...", "classes": [{"id": 0, "name": "..."}, ...]}.
//
// Presentation (the studio and the exported change map), optional per class in JSON: "colour"
// ("#rrggbb"), "hotkey" (one printable character), "las_code" (the LAS classification written
// when an export rewrites `classification`, 0..255). Defaults when absent: a fixed palette
// colour, the hotkey '0' + index for the first ten classes, and LAS code 1 ("unclassified") for
// the no-change class at index 0 and 64 + index for change classes (64..255 are user-definable
// in LAS 1.4, so change codes never collide with ASPRS ground/building/vegetation codes; the
// LAS writer switches to 1.4 PF 6+ for codes above 31). The built-ins are also shipped as
// resources/schemas/urb3dcd.json and ahn.json (the same content; the built-ins need no file).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace dc3dcd {

struct ClassSchema {
  std::string name;
  std::vector<int> ids;            // label value in files, per class index
  std::vector<std::string> names;  // display name, per class index
  // Presentation, per class index; empty (or shorter than ids) means "the default" (see above).
  std::vector<std::string> colours;   // "#rrggbb"
  std::vector<char> hotkeys;          // '\0': none
  std::vector<int> lasCodes;          // -1: default

  int size() const { return int(ids.size()); }
  // Class index of a label id, or -1.
  int indexOf(int id) const;
  // "0..6" or "0, 2, 5" — for error messages.
  std::string idList() const;
  // Display name of a label id ("class 9" when the schema has no such id).
  std::string nameOf(int id) const;

  // Presentation of class index c, defaults applied (see above).
  std::string colour(int c) const;   // "#rrggbb"
  char hotkey(int c) const;          // '\0' when none
  int lasCode(int c) const;          // 0..255
  // Class index whose hotkey is `key`, or -1.
  int indexOfHotkey(char key) const;

  static ClassSchema urb3dcd();
  static ClassSchema ahn();
  // A built-in by name ("urb3dcd", "ahn"); throws Error listing the known names.
  static ClassSchema builtin(const std::string& name);
  // Throws Error naming the field (and `source`, e.g. a file path) on a malformed schema: missing
  // or duplicate ids, negative ids, empty names, no classes; a colour not "#rrggbb", a hotkey
  // that is not one printable character or is used twice, a LAS code outside 0..255 or used twice.
  static ClassSchema fromJson(const nlohmann::json& j, const std::string& source = "class schema");
  static ClassSchema fromJsonFile(const std::string& path);
  // A built-in name, or else a path to a JSON schema file (the CLI's --classes).
  static ClassSchema load(const std::string& nameOrPath);
  // Every class with its presentation (defaults written out), readable by fromJson.
  nlohmann::json toJson() const;
};

}  // namespace dc3dcd
