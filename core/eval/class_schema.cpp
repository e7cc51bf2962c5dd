#include "eval/class_schema.h"

#include <cctype>
#include <fstream>
#include <set>
#include <sstream>

#include <functional>
#include <nlohmann/json.hpp>

#include "common/error.h"

namespace dc3dcd {

namespace {
ClassSchema make(std::string name, std::vector<std::string> names, std::vector<std::string> colours) {
  ClassSchema s;
  s.name = std::move(name);
  s.names = std::move(names);
  s.colours = std::move(colours);
  for (std::size_t i = 0; i < s.names.size(); ++i) s.ids.push_back(int(i));
  return s;
}

// Colours of classes that give none (qualitative, distinguishable on a dark 3-D view); the
// no-change class is grey so that changes stand out.
const char* const kPalette[] = {"#a0a0a0", "#e41a1c", "#ff7f00", "#4daf4a", "#a6d854", "#984ea3",
                                "#377eb8", "#ffd92f", "#f781bf", "#66c2a5", "#8da0cb", "#e5c494"};

bool isColour(const std::string& c) {
  if (c.size() != 7 || c[0] != '#') return false;
  for (std::size_t i = 1; i < 7; ++i)
    if (!std::isxdigit(static_cast<unsigned char>(c[i]))) return false;
  return true;
}

// Reads the optional presentation keys of classes[i] into the schema's per-class vectors.
void readPresentation(const nlohmann::json& c, const std::string& where, ClassSchema& s,
                      const std::function<void(const std::string&)>& fail) {
  std::string colour;
  if (c.contains("colour") || c.contains("color")) {
    const nlohmann::json& v = c.contains("colour") ? c["colour"] : c["color"];
    if (!v.is_string() || !isColour(v.get<std::string>()))
      fail(where + ".colour: expected \"#rrggbb\", found " + v.dump());
    colour = v.get<std::string>();
  }
  char hotkey = '\0';
  if (c.contains("hotkey")) {
    const nlohmann::json& v = c["hotkey"];
    const std::string key = v.is_string() ? v.get<std::string>()
                            : v.is_number_integer() ? std::to_string(v.get<long long>()) : std::string();
    if (key.size() != 1 || !std::isgraph(static_cast<unsigned char>(key[0])))
      fail(where + ".hotkey: expected one printable character, found " + v.dump());
    hotkey = key[0];
  }
  int code = -1;
  if (c.contains("las_code")) {
    const nlohmann::json& v = c["las_code"];
    if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() > 255)
      fail(where + ".las_code: expected an integer in 0..255, found " + v.dump());
    code = v.get<int>();
  }
  s.colours.push_back(colour);
  s.hotkeys.push_back(hotkey);
  s.lasCodes.push_back(code);
}
}  // namespace

int ClassSchema::indexOf(int id) const {
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == id) return int(i);
  return -1;
}

std::string ClassSchema::idList() const {
  bool contiguous = !ids.empty();
  for (std::size_t i = 1; i < ids.size(); ++i) contiguous = contiguous && ids[i] == ids[i - 1] + 1;
  std::ostringstream s;
  if (contiguous && ids.size() > 2) {
    s << ids.front() << ".." << ids.back();
  } else {
    for (std::size_t i = 0; i < ids.size(); ++i) s << (i ? ", " : "") << ids[i];
  }
  return s.str();
}

std::string ClassSchema::nameOf(int id) const {
  const int c = indexOf(id);
  return c >= 0 ? names[std::size_t(c)] : "class " + std::to_string(id);
}

std::string ClassSchema::colour(int c) const {
  if (std::size_t(c) < colours.size() && !colours[std::size_t(c)].empty()) return colours[std::size_t(c)];
  return kPalette[std::size_t(c) % (sizeof kPalette / sizeof kPalette[0])];
}

char ClassSchema::hotkey(int c) const {
  if (std::size_t(c) < hotkeys.size() && hotkeys[std::size_t(c)] != '\0') return hotkeys[std::size_t(c)];
  return c >= 0 && c < 10 ? char('0' + c) : '\0';
}

int ClassSchema::lasCode(int c) const {
  if (std::size_t(c) < lasCodes.size() && lasCodes[std::size_t(c)] >= 0) return lasCodes[std::size_t(c)];
  return c == 0 ? 1 : 64 + c;
}

int ClassSchema::indexOfHotkey(char key) const {
  for (int c = 0; c < size(); ++c)
    if (key != '\0' && hotkey(c) == key) return c;
  return -1;
}

ClassSchema ClassSchema::urb3dcd() {
  return make("urb3dcd",
              {"Unchanged", "New building", "Demolition", "New vegetation", "Vegetation growth",
               "Missing vegetation", "Mobile objects"},
              {"#a0a0a0", "#e41a1c", "#ff7f00", "#4daf4a", "#a6d854", "#984ea3", "#377eb8"});
}

ClassSchema ClassSchema::ahn() {
  return make("ahn", {"Unchanged", "New building", "Demolition", "New clutter"},
              {"#a0a0a0", "#e41a1c", "#ff7f00", "#377eb8"});
}

ClassSchema ClassSchema::builtin(const std::string& name) {
  if (name == "urb3dcd") return urb3dcd();
  if (name == "ahn") return ahn();
  throw Error("unknown class schema '" + name + "' (built-in: urb3dcd, ahn; or a JSON file)");
}

ClassSchema ClassSchema::fromJson(const nlohmann::json& j, const std::string& source) try {
  auto fail = [&](const std::string& what) { throw Error(source + ": " + what); };
  if (!j.is_object()) fail("expected a JSON object with \"classes\"");
  ClassSchema s;
  s.name = "custom";
  if (j.contains("name")) {
    if (!j["name"].is_string()) fail("name: expected a string");
    s.name = j["name"].get<std::string>();
  }
  if (!j.contains("classes") || !j["classes"].is_array() || j["classes"].empty())
    fail("\"classes\" must be a non-empty array of {\"id\", \"name\"}");
  std::set<int> seen;
  for (std::size_t i = 0; i < j["classes"].size(); ++i) {
    const nlohmann::json& c = j["classes"][i];
    const std::string where = "classes[" + std::to_string(i) + "]";
    if (!c.is_object() || !c.contains("id") || !c["id"].is_number_integer())
      fail(where + ".id: expected an integer");
    if (!c.contains("name") || !c["name"].is_string() || c["name"].get<std::string>().empty())
      fail(where + ".name: expected a non-empty string");
    const int id = c["id"].get<int>();
    if (id < 0) fail(where + ".id: " + std::to_string(id) + " is negative");
    if (!seen.insert(id).second) fail(where + ".id: " + std::to_string(id) + " appears twice");
    s.ids.push_back(id);
    s.names.push_back(c["name"].get<std::string>());
    readPresentation(c, where, s, fail);
  }
  // Defaults applied, a hotkey or LAS code used twice would make a key or a code ambiguous.
  std::set<char> keys;
  std::set<int> codes;
  for (int c = 0; c < s.size(); ++c) {
    const std::string where = "classes[" + std::to_string(c) + "]";
    if (s.hotkey(c) != '\0' && !keys.insert(s.hotkey(c)).second)
      fail(where + ".hotkey: '" + std::string(1, s.hotkey(c)) + "' is used by another class");
    if (s.lasCode(c) > 255)
      fail(where + ".las_code: the default 64 + index is above 255; give \"las_code\"");
    if (!codes.insert(s.lasCode(c)).second)
      fail(where + ".las_code: " + std::to_string(s.lasCode(c)) + " is used by another class");
  }
  return s;
} catch (const nlohmann::json::exception& e) {
  // A field of another JSON type than expected (an object for a string): still one clean error.
  throw Error(source + ": a field has an unexpected type: " + e.what());
}

ClassSchema ClassSchema::fromJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throwFileError(path, "cannot open the class schema");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number too big
    throwFileError(path, std::string("not valid JSON (") + e.what() + ")");
  }
  return fromJson(j, path);
}

ClassSchema ClassSchema::load(const std::string& nameOrPath) {
  if (nameOrPath == "urb3dcd" || nameOrPath == "ahn") return builtin(nameOrPath);
  if (!std::ifstream(nameOrPath).good())
    throw Error("unknown class schema '" + nameOrPath + "' (built-in: urb3dcd, ahn; or a JSON file)");
  return fromJsonFile(nameOrPath);
}

nlohmann::json ClassSchema::toJson() const {
  nlohmann::json classes = nlohmann::json::array();
  for (int c = 0; c < size(); ++c) {
    nlohmann::json j = {{"id", ids[std::size_t(c)]}, {"name", names[std::size_t(c)]}, {"colour", colour(c)},
                        {"las_code", lasCode(c)}};
    if (hotkey(c) != '\0') j["hotkey"] = std::string(1, hotkey(c));
    classes.push_back(j);
  }
  return {{"name", name}, {"classes", classes}};
}

}  // namespace dc3dcd
