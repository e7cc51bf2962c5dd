// The random-forest baseline's forest (baselines/random_forest.h, OpenCV's RTrees in the
// dc3dcd-forest module): it learns a class that no single feature threshold gives, its vote share
// is a confidence, a saved forest predicts exactly as before, corrupt files are refused by name,
// and the class-balanced draw of training rows takes every rare point.
#include <cmath>
#include <filesystem>
#include <fstream>

#include "baselines/random_forest.h"
#include "common/error.h"
#include "common/rng.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

// Class 0 inside a disc, 1 in the upper-right outside it, 2 elsewhere; 3 noise features.
void problem(std::size_t n, std::uint64_t seed, std::vector<float>& x, std::vector<std::int32_t>& y) {
  Rng rng(seed);
  x.assign(n * 5, 0);
  y.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 5; ++d) x[i * 5 + d] = float(uniform01(rng));
    const double a = x[i * 5] - 0.5, b = x[i * 5 + 1] - 0.5;
    y[i] = a * a + b * b < 0.09 ? 0 : (a > 0 && b > 0 ? 1 : 2);
  }
}

}  // namespace

TEST_CASE("balanced training rows: rare classes whole, the rest an equal share, deterministic") {
  std::vector<std::int32_t> label;
  for (int i = 0; i < 1000; ++i) label.push_back(0);
  for (int i = 0; i < 30; ++i) label.push_back(1);
  for (int i = 0; i < 300; ++i) label.push_back(2);
  for (int i = 0; i < 50; ++i) label.push_back(-1);
  const std::vector<std::size_t> rows = balancedTrainingRows(label, 3, 330, 7);
  std::int64_t count[3] = {0, 0, 0};
  for (std::size_t r : rows) {
    REQUIRE(label[r] >= 0);
    ++count[label[r]];
  }
  CHECK_EQ(count[1], 30);   // all of the rare class
  CHECK_EQ(count[0], 150);  // (330 - 30) / 2
  CHECK_EQ(count[2], 150);
  CHECK(rows == balancedTrainingRows(label, 3, 330, 7));
  CHECK(rows != balancedTrainingRows(label, 3, 330, 8));
  CHECK_EQ(balancedTrainingRows(label, 3, 100000, 7).size(), std::size_t(1330));
}

TEST_CASE("random forest: learns a disc and a quadrant, confidence, save/load predicts the same") {
  std::string why;
  if (!RandomForest::available(&why)) {
    CHECK_THROWS_WITH(RandomForest::library(), "random forest");  // a build without it says so
    SKIP(why);
  }
  CHECK(RandomForest::library().find("RTrees") != std::string::npos);
  std::vector<float> x, tx;
  std::vector<std::int32_t> y, ty;
  problem(4000, 1, x, y);
  problem(2000, 2, tx, ty);
  y[5] = -1;  // unlabelled rows are left out
  ForestOptions o;
  o.trees = 30;
  o.maxSamples = 3000;
  const RandomForest f = RandomForest::train(x, 5, y, 3, o);
  CHECK_EQ(f.classes(), 3);
  CHECK_EQ(f.dims(), 5);
  CHECK(f.trainingRows() <= 3000);
  std::vector<std::int32_t> cls;
  std::vector<float> conf;
  winningClasses(f.voteShares(tx), f.classes(), cls, conf);
  REQUIRE(cls.size() == ty.size());
  std::size_t right = 0;
  double confRight = 0, confWrong = 0;
  for (std::size_t i = 0; i < cls.size(); ++i) {
    CHECK(conf[i] > 0 && conf[i] <= 1);
    if (cls[i] == ty[i]) ++right, confRight += conf[i];
    else confWrong += conf[i];
  }
  CHECK(double(right) / double(cls.size()) > 0.93);
  // Every class's share of the votes: rows of 3 that sum to 1, the winner's the confidence.
  const std::vector<float> shares = f.voteShares(tx);
  REQUIRE(shares.size() == 3 * tx.size() / 5);
  for (std::size_t i = 0; i < cls.size(); ++i) {
    CHECK_NEAR(shares[3 * i] + shares[3 * i + 1] + shares[3 * i + 2], 1.0, 1e-5);
    CHECK_EQ(shares[3 * i + std::size_t(cls[i])], conf[i]);
  }
  CHECK(confRight / double(right) > confWrong / double(std::max<std::size_t>(cls.size() - right, 1)));
  const std::string path = test::tempDir() + "/disc.rf";
  f.save(path, {{"note", "test"}});
  CHECK(RandomForest::isForestFile(path));
  nlohmann::json header;
  const RandomForest back = RandomForest::load(path, &header);
  CHECK_EQ(header["note"].get<std::string>(), std::string("test"));
  CHECK_EQ(header["classes"].get<int>(), 3);
  std::vector<std::int32_t> cls2;
  std::vector<float> conf2;
  winningClasses(back.voteShares(tx), back.classes(), cls2, conf2);
  CHECK(cls2 == cls);
  CHECK(conf2 == conf);
  // Same data and options, same forest.
  std::vector<std::int32_t> cls3;
  winningClasses(RandomForest::train(x, 5, y, 3, o).voteShares(tx), 3, cls3, conf2);
  CHECK(cls3 == cls);
}

TEST_CASE("random forest files: truncated, corrupt, foreign are refused naming the file") {
  const std::string dir = test::tempDir();
  CHECK_THROWS_WITH(RandomForest::load(dir + "/none.rf"), "none.rf");
  std::ofstream(dir + "/text.rf") << "hello";
  CHECK(!RandomForest::isForestFile(dir + "/text.rf"));
  CHECK_THROWS_WITH(RandomForest::load(dir + "/text.rf"), "not a dc3dcd random-forest file");
  if (!RandomForest::available()) return;
  std::vector<float> x;
  std::vector<std::int32_t> y;
  problem(500, 3, x, y);
  ForestOptions o;
  o.trees = 5;
  const std::string path = dir + "/small.rf";
  RandomForest::train(x, 5, y, 3, o).save(path, {});
  const auto size = std::filesystem::file_size(path);
  std::filesystem::copy_file(path, dir + "/cut.rf");
  std::filesystem::resize_file(dir + "/cut.rf", size - 40);
  CHECK_THROWS_WITH(RandomForest::load(dir + "/cut.rf"), "cut.rf");
  std::filesystem::copy_file(path, dir + "/flipped.rf");
  {
    std::fstream f(dir + "/flipped.rf", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff(size - 100));
    f.put('\x5a');
  }
  CHECK_THROWS_WITH(RandomForest::load(dir + "/flipped.rf"), "corrupt random forest");
  CHECK_THROWS_WITH(RandomForest::train(x, 5, std::vector<std::int32_t>(y.size(), -1), 3, o), "no labelled point");
  CHECK_THROWS_WITH(RandomForest::train(x, 4, y, 3, o), "feature values");
}
