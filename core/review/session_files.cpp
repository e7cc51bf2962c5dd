#include "review/session_files.h"

#include <filesystem>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "review/work_folder.h"

namespace dc3dcd {

namespace fs = std::filesystem;

bool isSessionFile(const std::string& path) {
  if (!fs::is_regular_file(path)) return false;
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  return j.is_object() && j.value("format", std::string()) == "dc3dcd-session";
}

std::string locateSessionInput(const std::string& sessionPath, const std::string& input) {
  if (input.empty()) return input;
  const fs::path p(input);
  const fs::path beside = fs::path(sessionPath).parent_path() / p;
  return p.is_relative() && !fs::exists(p) && fs::exists(beside) ? beside.string() : p.string();
}

ReviewInputs locatedInputs(const ReviewSession& session) {
  ReviewInputs in = session.inputs();
  for (std::string* p : {&in.epoch1, &in.epoch2, &in.clusters, &in.model}) *p = locateSessionInput(session.path(), *p);
  return in;
}

void normaliseClusterIds(std::vector<std::int32_t>& ids) {
  for (auto& v : ids)
    if (v < 0 || v == 65535) v = -1;
}

std::vector<std::int32_t> resumedClusterIds(const ReviewSession& session, std::vector<std::int32_t> ids,
                                            std::size_t epoch2Points, std::string path) {
  if (path.empty()) path = locatedInputs(session).clusters;
  if (ids.size() != epoch2Points)
    throwFileError(path, std::to_string(ids.size()) + " cluster ids for " + std::to_string(epoch2Points) + " epoch-2 points");
  normaliseClusterIds(ids);
  std::map<std::int32_t, std::int64_t> counts;
  for (auto v : ids)
    if (v >= 0) ++counts[v];
  ClusterStatsTable fresh;
  for (const auto& [id, n] : counts) {
    ClusterStats c;
    c.id = id;
    c.points = n;
    fresh.clusters.push_back(c);
  }
  session.checkSameClusters(fresh);
  return ids;
}

SessionChoice chooseSession(const std::string& explicitPath, const std::string& epoch2, const std::string& clusters) {
  SessionChoice c;
  auto tryLoad = [&](const std::string& p) {
    c.path = p;
    if (fs::exists(p)) c.existing.emplace(ReviewSession::load(p));
  };
  if (!explicitPath.empty()) {
    tryLoad(explicitPath);
    return c;
  }
  tryLoad(ReviewSession::defaultPath(epoch2));
  if (!c.existing) return c;
  std::error_code ec;
  const std::string reviewed = locatedInputs(*c.existing).clusters;
  if (reviewed == clusters || (fs::exists(reviewed) && fs::exists(clusters) && fs::equivalent(reviewed, clusters, ec)))
    return c;
  c.existing.reset();  // the default file reviews other clusters: these get their own
  tryLoad((fs::path(workFolderFor(epoch2)) /
           (fs::path(epoch2).stem().string() + "." + fs::path(clusters).stem().string() + ".session.json"))
              .string());
  return c;
}

}  // namespace dc3dcd
