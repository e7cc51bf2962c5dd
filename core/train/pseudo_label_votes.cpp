#include "train/pseudo_label_votes.h"

#include <algorithm>
#include <string>

#include "common/error.h"

namespace dc3dcd {

void PseudoLabelVotes::add(std::uint32_t point, std::int32_t cluster) {
  if (point >= points_ || cluster < 0)
    throw Error("pseudo-label votes: point " + std::to_string(point) + " / cluster " + std::to_string(cluster) +
                " out of range");
  votes_.push_back(std::uint64_t(point) << 32 | std::uint32_t(cluster));
}

std::vector<std::int32_t> PseudoLabelVotes::labels() const {
  std::vector<std::uint64_t> sorted = votes_;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::int32_t> out(points_, -1);
  for (std::size_t a = 0; a < sorted.size();) {
    const std::uint32_t point = std::uint32_t(sorted[a] >> 32);
    std::size_t bestRun = 0;
    while (a < sorted.size() && std::uint32_t(sorted[a] >> 32) == point) {
      std::size_t b = a;
      while (b < sorted.size() && sorted[b] == sorted[a]) ++b;
      // Clusters come in ascending order: a strictly longer run is needed to replace the
      // current winner, so ties keep the smallest id.
      if (b - a > bestRun) {
        bestRun = b - a;
        out[point] = std::int32_t(std::uint32_t(sorted[a]));
      }
      a = b;
    }
  }
  return out;
}

}  // namespace dc3dcd
