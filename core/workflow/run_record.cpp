#include "workflow/run_record.h"

#include <ctime>

#include "common/atomic_file.h"
#include "compute/compute_threads.h"

namespace dc3dcd {

namespace {
constexpr const char* kUserId = "dc3dcd";
constexpr std::uint16_t kRecordId = 1;
}  // namespace

nlohmann::json makeRunRecord(const std::string& command, std::uint64_t seed, const nlohmann::json& config) {
  char when[32] = {0};
  const std::time_t now = std::time(nullptr);
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return {{"tool", std::string("dc3dcd ") + DC3DCD_VERSION},
          {"command", command},
          {"seed", seed},
          {"config", config},
          // What else a result depends on: the thread count (reductions), and how idle threads wait.
          {"threads", computeThreads()},
          {"openmp_wait_policy", openMpWaitPolicy()},
          {"utc", when}};
}

void attachRunRecord(PointCloud& cloud, const nlohmann::json& record) {
  auto& vlrs = cloud.header().vlrs;
  for (auto it = vlrs.begin(); it != vlrs.end();)
    it = it->userId == kUserId && it->recordId == kRecordId ? vlrs.erase(it) : it + 1;
  Vlr vlr;
  vlr.userId = kUserId;
  vlr.recordId = kRecordId;
  vlr.description = "run record (JSON)";
  const std::string text = record.dump();
  vlr.data.assign(text.begin(), text.end());
  vlrs.push_back(std::move(vlr));
}

nlohmann::json runRecordOf(const PointCloud& cloud) {
  for (const auto& v : cloud.header().vlrs)
    if (v.userId == kUserId && v.recordId == kRecordId)
      return nlohmann::json::parse(v.data.begin(), v.data.end(), nullptr, false);
  return nullptr;
}

void writeJsonFile(const std::string& path, const nlohmann::json& value) {
  writeTextFileAtomically(path, value.dump(2) + "\n");
}

}  // namespace dc3dcd
