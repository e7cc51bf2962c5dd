// The random forest's vote at prediction (workflow/forest_job.h): a point's votes averaged over
// its neighbours within the vote radius (a lone outvoted point takes its neighbours' class, points
// beyond the radius do not count, the chunked pass equals a direct sum), and the votes weighed by
// the training labels' class shares (0 keeps the vote, 1 is Bayes' rule, rows sum to 1).
#include <cmath>

#include "cloud/point_cloud.h"
#include "common/rng.h"
#include "testing.h"
#include "workflow/forest_job.h"

using namespace dc3dcd;

namespace {

std::vector<std::int32_t> classesOf(const std::vector<float>& shares, int classes) {
  std::vector<std::int32_t> cls;
  std::vector<float> share;
  winningClasses(shares, classes, cls, share);
  return cls;
}

}  // namespace

TEST_CASE("neighbourhood votes: a lone point takes its neighbours' class within the radius, not beyond") {
  PointCloud line;
  for (int i = 0; i < 10; ++i) line.appendPoint({1000.0 + i, 2000.0, 5.0});  // 1 m apart
  line.appendPoint({1100.0, 2000.0, 5.0});                                     // far from all
  std::vector<float> shares(11 * 2, 0.0f);
  for (int i = 0; i < 11; ++i) shares[std::size_t(2 * i + (i == 5 || i == 10 ? 1 : 0))] = 1.0f;

  const std::vector<float> wide = neighbourhoodVotes(line, shares, 2, 1.5f);
  CHECK_NEAR(wide[2 * 5], 2.0 / 3.0, 1e-6);  // points 4, 5, 6
  CHECK_NEAR(wide[2 * 4 + 1], 1.0 / 3.0, 1e-6);
  CHECK_NEAR(wide[2 * 0], 1.0, 1e-6);        // points 0, 1
  const std::vector<std::int32_t> cls = classesOf(wide, 2);
  CHECK_EQ(cls[5], 0);   // outvoted
  CHECK_EQ(cls[10], 1);  // alone: its own vote
  for (int i = 0; i < 10; ++i) CHECK_EQ(cls[std::size_t(i)], 0);

  const std::vector<float> narrow = neighbourhoodVotes(line, shares, 2, 0.5f);
  CHECK(narrow == shares);  // each point alone
  CHECK_THROWS_WITH(neighbourhoodVotes(line, std::vector<float>(5), 2, 1.0f), "neighbourhood votes");
}

TEST_CASE("neighbourhood votes: the chunked pass over 40 000 points is the mean over the ball, computed directly") {
  PointCloud grid;
  Rng rng(3);
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j) grid.appendPoint({0.1 * i, 0.1 * j, 0.05 * uniform01(rng)});
  const int classes = 3;
  std::vector<float> shares(grid.size() * classes);
  for (float& s : shares) s = float(uniform01(rng));
  const float radius = 0.25f;
  const std::vector<float> mean = neighbourhoodVotes(grid, shares, classes, radius);
  // Points in the first, second and last chunks of 16 384, and on a chunk's edge.
  for (std::size_t p : {std::size_t(0), std::size_t(777), std::size_t(16383), std::size_t(16384), std::size_t(39999)}) {
    std::vector<double> sum(classes, 0.0);
    std::size_t count = 0;
    for (std::size_t q = 0; q < grid.size(); ++q)
      if ((grid.offsetAt(q) - grid.offsetAt(p)).norm() <= radius) {
        ++count;
        for (int c = 0; c < classes; ++c) sum[std::size_t(c)] += shares[q * classes + std::size_t(c)];
      }
    REQUIRE(count > 4);
    REQUIRE(count < 64);  // under the neighbour cap: every one counts
    for (int c = 0; c < classes; ++c) CHECK_NEAR(mean[p * classes + std::size_t(c)], sum[std::size_t(c)] / double(count), 1e-5);
  }
}

TEST_CASE("prior weighting: 0 keeps the balanced vote, 1 is Bayes' rule under the training shares, rows sum to 1") {
  const std::vector<double> classShare = {0.99, 0.01};  // unchanged, a rare change
  std::vector<float> shares = {0.4f, 0.6f, 0.9f, 0.1f, 0.0f, 0.0f};
  std::vector<float> same = shares;
  weighVotesByPrior(same, classShare, 0.0);
  for (std::size_t i = 0; i < 4; ++i) CHECK_NEAR(same[i], shares[i], 1e-6);
  CHECK_EQ(classesOf(same, 2)[0], 1);  // the balanced forest calls the rare change

  std::vector<float> bayes = shares;
  weighVotesByPrior(bayes, classShare, 1.0);
  CHECK_NEAR(bayes[0], 0.4 * 0.99 / (0.4 * 0.99 + 0.6 * 0.01), 1e-6);
  CHECK_NEAR(bayes[0] + bayes[1], 1.0, 1e-6);
  CHECK_EQ(classesOf(bayes, 2)[0], 0);  // under the priors, unchanged
  CHECK_EQ(bayes[4], 0.0f);             // a row without votes stays without
  CHECK_EQ(bayes[5], 0.0f);

  std::vector<float> half = shares;
  weighVotesByPrior(half, classShare, 0.5);
  CHECK(half[1] < same[1]);  // between the two
  CHECK(half[1] > bayes[1]);
  std::vector<float> four(4, 0.25f);  // not rows of 3
  CHECK_THROWS_WITH(weighVotesByPrior(four, {0.5, 0.3, 0.2}, 0.5), "prior weighting");
}
