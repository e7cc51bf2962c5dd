// A class map as clusters to review (refine's map, a supervised model's): clusters cut by class,
// the majority part keeping its id, new ids above all others, and a session named from them
// drawing exactly the class map.
#include "review/class_map_clusters.h"
#include "review/review_session.h"
#include "cluster_tables.h"
#include "testing.h"

using namespace dc3dcd;

namespace {
// The class each point gets through a session's mapping over the map's clusters.
std::vector<int> classesThroughSession(const ReviewSession& s, const std::vector<std::int32_t>& ids) {
  std::vector<int> out;
  for (auto id : ids) out.push_back(id < 0 ? kUnassigned : s.classOf(id));
  return out;
}

}  // namespace

TEST_CASE("a cluster the map splits keeps its id for its majority class, the rest get new ids") {
  // Cluster 3: classes 1,1,1,2 (split); cluster 7: all 0 (kept); a point without a cluster.
  const std::vector<std::int32_t> cluster{3, 3, 3, 3, 7, 7, -1};
  const std::vector<int> code{1, 1, 1, 2, 0, 0, 4};
  const ClassMapClusters m = clustersOfClassMap(cluster, code);
  CHECK(m.clusterOfPoint == (std::vector<std::int32_t>{3, 3, 3, 8, 7, 7, -1}));
  CHECK(m.splitClusters == 1);
  CHECK(m.classOf.size() == 3u);
  CHECK(m.classOf.at(3) == 1);
  CHECK(m.classOf.at(8) == 2);
  CHECK(m.classOf.at(7) == 0);
}

TEST_CASE("points without a class form an unnamed part; ties keep the smaller code") {
  const std::vector<std::int32_t> cluster{0, 0, 0, 0, 1, 1};
  const std::vector<int> code{5, 5, 255, -1, 2, 1};
  const ClassMapClusters m = clustersOfClassMap(cluster, code);
  // Cluster 0: two of class 5, two without class (255 and -1 are the same "none"): a tie, and
  // "none" (kUnassigned = -1) is the smaller code, so it keeps id 0 and class 5 moves to id 2.
  CHECK(m.clusterOfPoint[2] == m.clusterOfPoint[3]);
  CHECK(m.classOf.at(m.clusterOfPoint[2]) == kUnassigned);
  CHECK(m.clusterOfPoint[0] == 2);
  CHECK(m.classOf.at(2) == 5);
  // Cluster 1: one point each of classes 1 and 2: class 1 keeps id 1, class 2 gets 3.
  CHECK(m.clusterOfPoint[5] == 1);
  CHECK(m.clusterOfPoint[4] == 3);
  CHECK(m.splitClusters == 2);
}

TEST_CASE("a length mismatch is an error, not a silent map") {
  CHECK_THROWS_WITH(clustersOfClassMap({0, 1}, {1}), "1 classes for 2 clustered points");
}

TEST_CASE("a session named from the map's clusters draws exactly the class map") {
  const std::vector<std::int32_t> cluster{0, 0, 0, 1, 1, 2, 2, 2, 2, -1};
  const std::vector<int> code{1, 2, 1, 3, 3, 0, 0, 4, 255, 1};
  const ClassMapClusters m = clustersOfClassMap(cluster, code);
  ReviewSession s = ReviewSession::create({"/d/e1.las", "/d/e2.las", "/d/refined.txt", "cluster_id"},
                                          ClassSchema::urb3dcd(), reviewtest::tableOfIds(m.clusterOfPoint));
  const int named = nameClassMapClusters(s, m.classOf);
  CHECK(named == 5);  // parts: 0/1, 0/2, 1/3, 2/0, 2/4 named; 2/none stays unnamed
  std::vector<int> expected;
  for (std::size_t i = 0; i < code.size(); ++i)
    expected.push_back(cluster[i] < 0 || code[i] == 255 ? kUnassigned : code[i]);
  CHECK(classesThroughSession(s, m.clusterOfPoint) == expected);
  // One command per class: undo takes back the last class's names only.
  CHECK(s.undoStack().size() == 5u);  // classes 0, 1, 2, 3, 4
  REQUIRE(s.undo());
  CHECK(s.classOf(m.clusterOfPoint[7]) == kUnassigned);
  CHECK(s.classOf(m.clusterOfPoint[3]) == 3);
}
