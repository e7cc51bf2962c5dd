// Binary change scores (the paper's AHN binary table): truth collapsed to unchanged / changed,
// clusters mapped onto those two by majority directly — not through the multiclass mapping.
#include <nlohmann/json.hpp>

#include "eval/binary_change.h"
#include "testing.h"

using namespace dc3dcd;

TEST_CASE("binary ids: the no-change class is 0, every change class 1, an unknown id is refused") {
  const ClassSchema u = ClassSchema::urb3dcd();
  const std::vector<std::int32_t> ids{0, 1, 2, 3, 4, 5, 6, 0};
  const std::vector<std::int32_t> b = binaryIds(ids, u, "truth.txt");
  CHECK((b == std::vector<std::int32_t>{0, 1, 1, 1, 1, 1, 1, 0}));
  CHECK_THROWS_WITH(binaryIds({0, 9}, u, "truth.txt"), "truth.txt");
}

TEST_CASE("binary evaluation: majority onto {unchanged, changed}, the paper's mAcc and two IoUs") {
  const ClassSchema u = ClassSchema::urb3dcd();
  // Cluster 0: mostly unchanged. Cluster 1: two change classes, changed. Cluster 2: mostly
  // unchanged. Cluster 3: unchanged is its largest class (2 of 5), yet 3 of 5 points changed.
  const std::vector<std::int32_t> clusters{0, 0, 0, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 3};
  const std::vector<std::int32_t> truth{0, 0, 1, 2, 3, 3, 4, 0, 0, 0, 0, 0, 1, 2, 3};
  const EvalReport multi = evaluateClustering(clusters, truth, u);
  CHECK_EQ(multi.mapping[3], 0);  // the multiclass majority calls cluster 3 unchanged
  const EvalReport r = evaluateClustering(clusters, binaryIds(truth, u, "truth"), binarySchema());
  CHECK((r.mapping == std::vector<int>{0, 1, 0, 1}));
  // truth unchanged: 5 predicted unchanged, 2 changed; truth changed: 2 unchanged, 6 changed.
  CHECK_EQ(r.confusion.at(0, 0), std::int64_t(5));
  CHECK_EQ(r.confusion.at(0, 1), std::int64_t(2));
  CHECK_EQ(r.confusion.at(1, 0), std::int64_t(2));
  CHECK_EQ(r.confusion.at(1, 1), std::int64_t(6));
  const nlohmann::json s = binaryScores(r);
  CHECK_NEAR(s["IoU_unchanged"].get<double>(), 5.0 / 9.0, 1e-12);
  CHECK_NEAR(s["IoU_changed"].get<double>(), 6.0 / 10.0, 1e-12);
  CHECK_NEAR(s["mAcc"].get<double>(), (5.0 / 7.0 + 6.0 / 8.0) / 2, 1e-12);
  CHECK(binaryScoresLine(s).find("IoU changed 60.00%") != std::string::npos);
  CHECK_THROWS_WITH(binaryScores(multi), "7 classes");
}
