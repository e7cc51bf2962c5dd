// "Same seed, same result; log the seed and the configuration with every output": a run record
// (tool version, command, seed, configuration, time) is written beside every output as JSON and
// attached to every LAS output as a VLR (user id "dc3dcd", record 1), where `lasinfo`/`pdal info`
// users will see it.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "cloud/point_cloud.h"

namespace dc3dcd {

nlohmann::json makeRunRecord(const std::string& command, std::uint64_t seed, const nlohmann::json& config);
// Replaces any earlier dc3dcd run-record VLR of the cloud's header.
void attachRunRecord(PointCloud& cloud, const nlohmann::json& record);
// The record attached to a cloud read back from a LAS file; null when there is none.
nlohmann::json runRecordOf(const PointCloud& cloud);
// Writes `path` (JSON, pretty-printed, atomically).
void writeJsonFile(const std::string& path, const nlohmann::json& value);

}  // namespace dc3dcd
