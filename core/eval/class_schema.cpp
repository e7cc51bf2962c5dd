#include "eval/class_schema.h"

#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/error.h"

namespace dc3dcd {

namespace {
ClassSchema make(std::string name, std::vector<std::string> names) {
  ClassSchema s;
  s.name = std::move(name);
  s.names = std::move(names);
  for (std::size_t i = 0; i < s.names.size(); ++i) s.ids.push_back(int(i));
  return s;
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

ClassSchema ClassSchema::urb3dcd() {
  return make("urb3dcd", {"Unchanged", "New building", "Demolition", "New vegetation",
                          "Vegetation growth", "Missing vegetation", "Mobile objects"});
}

ClassSchema ClassSchema::ahn() {
  return make("ahn", {"Unchanged", "New building", "Demolition", "New clutter"});
}

ClassSchema ClassSchema::builtin(const std::string& name) {
  if (name == "urb3dcd") return urb3dcd();
  if (name == "ahn") return ahn();
  throw Error("unknown class schema '" + name + "' (built-in: urb3dcd, ahn; or a JSON file)");
}

ClassSchema ClassSchema::fromJson(const nlohmann::json& j, const std::string& source) {
  auto fail = [&](const std::string& what) { throw Error(source + ": " + what); };
  if (!j.is_object()) fail("expected a JSON object with \"classes\"");
  ClassSchema s;
  s.name = j.value("name", std::string("custom"));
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
  }
  return s;
}

ClassSchema ClassSchema::fromJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throwFileError(path, "cannot open the class schema");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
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
  for (std::size_t i = 0; i < ids.size(); ++i) classes.push_back({{"id", ids[i]}, {"name", names[i]}});
  return {{"name", name}, {"classes", classes}};
}

}  // namespace dc3dcd
