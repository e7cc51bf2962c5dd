// How every reader of a review session finds and opens what it names, in one place: the studio
// (open, resume, new clusters), `apply-mapping SESSION`, `refine SESSION`, `train --supervised
// SESSION`. Qt-free; tested in tests/review/test_session_files.cpp.
//   - A session's input paths: as written when they exist from where we run, else beside the
//     session file (a folder of a pair and its session moved together still opens).
//   - Cluster ids as files hold them: negative ids and the uint16 no-data value 65535 mean "no
//     cluster" (-1).
//   - Resuming checks the clusters file against the session's table (same ids, same sizes), so a
//     mapping never lands on a re-run clustering.
//   - Which session file a pair and clusters get: the explicit one; else the default beside epoch 2
//     (review/work_folder.h) when absent or reviewing these clusters; else one named after the
//     clusters file. An existing file is loaded, never overwritten (a bad one throws).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "review/review_session.h"

namespace dc3dcd {

// True when `path` is a review session file (JSON whose "format" is "dc3dcd-session").
bool isSessionFile(const std::string& path);

// A session input as the session names it: a relative path is taken from where we run, else from
// beside the session file (the studio writes them relative to nothing in particular).
std::string locateSessionInput(const std::string& sessionPath, const std::string& input);

// The session's inputs with every path located (locateSessionInput).
ReviewInputs locatedInputs(const ReviewSession& session);

// -1 for every id < 0 or == 65535 (the uint16 no-data value of our cluster_id channels).
void normaliseClusterIds(std::vector<std::int32_t>& ids);

// `ids` (read again from `path`, the session's clusters file by default) normalised and checked:
// one per epoch-2 point, and the clusters the session was made on (ReviewSession::checkSameClusters);
// throws Error naming the file otherwise.
std::vector<std::int32_t> resumedClusterIds(const ReviewSession& session, std::vector<std::int32_t> ids,
                                            std::size_t epoch2Points, std::string path = {});

struct SessionChoice {
  std::string path;                       // where the session is (or will be) saved
  std::optional<ReviewSession> existing;  // loaded when that file exists
};
SessionChoice chooseSession(const std::string& explicitPath, const std::string& epoch2, const std::string& clusters);

}  // namespace dc3dcd
