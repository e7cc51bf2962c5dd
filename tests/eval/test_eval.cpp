// Evaluation metrics of reference-method.md §6 on hand-computed examples.
#include <cmath>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "common/rng.h"
#include "eval/class_schema.h"
#include "eval/clustering_metrics.h"
#include "eval/confusion_matrix.h"
#include "eval/eval_report.h"
#include "testing.h"

using namespace dc3dcd;

TEST_CASE("metrics from a hand-computed confusion matrix, absent classes included") {
  // rows truth, columns prediction. Class 2 is in the truth but never predicted, class 3 absent
  // from both, class 4 predicted once but absent from the truth.
  const std::int64_t m[5][5] = {{5, 1, 0, 0, 1}, {2, 3, 0, 0, 0}, {1, 1, 0, 0, 0}, {0, 0, 0, 0, 0}, {0, 0, 0, 0, 0}};
  ConfusionMatrix cm(5);
  for (int t = 0; t < 5; ++t)
    for (int p = 0; p < 5; ++p)
      if (m[t][p]) cm.add(t, p, m[t][p]);
  CHECK_EQ(cm.total(), std::int64_t(14));
  const ClassMetrics r = computeMetrics(cm);
  // support 7, 5, 2, 0, 0; predicted 8, 5, 0, 0, 1.
  CHECK_NEAR(r.iou[0], 5.0 / 10, 1e-15);  // 5 / (7 + 8 − 5)
  CHECK_NEAR(r.iou[1], 3.0 / 7, 1e-15);   // 3 / (5 + 5 − 3)
  CHECK_EQ(r.iou[2], 0.0);
  CHECK_EQ(r.iou[3], 0.0);  // empty union: 0 (the reference's 1e-8 convention gives ≈ 0)
  CHECK_EQ(r.iou[4], 0.0);
  CHECK_NEAR(r.recall[0], 5.0 / 7, 1e-15);
  CHECK_NEAR(r.recall[1], 3.0 / 5, 1e-15);
  CHECK_EQ(r.recall[2], 0.0);
  CHECK(std::isnan(r.recall[3]) && std::isnan(r.recall[4]));
  CHECK_NEAR(r.mIoUChange, (3.0 / 7) / 4, 1e-15);         // classes 1..4, absent ones count 0
  CHECK_NEAR(r.mIoU, (0.5 + 3.0 / 7) / 4, 1e-15);         // classes 0, 1, 2, 4 have a union
  CHECK_NEAR(r.mAcc, (5.0 / 7 + 3.0 / 5 + 0) / 3, 1e-15);  // classes 0, 1, 2 are in the truth
  CHECK_NEAR(r.overallAccuracy, 8.0 / 14, 1e-15);
  CHECK(r.support == std::vector<std::int64_t>({7, 5, 2, 0, 0}));
  CHECK(r.predicted == std::vector<std::int64_t>({8, 5, 0, 0, 1}));

  ConfusionMatrix perfect(3);
  const std::vector<std::int32_t> labels = {0, 1, 2, 2, 1};
  perfect.addLabels(labels.data(), labels.data(), 5);
  const ClassMetrics p = computeMetrics(perfect);
  CHECK_EQ(p.mIoUChange, 1.0);
  CHECK_EQ(p.mAcc, 1.0);
  CHECK_EQ(p.overallAccuracy, 1.0);
  const std::vector<std::int32_t> bad = {0, 3};
  CHECK_THROWS_WITH(perfect.addLabels(bad.data(), bad.data(), 2), "at point 1");
  CHECK_THROWS_WITH(computeMetrics(ConfusionMatrix(3)), "no point");
}

TEST_CASE("NMI: identical, independent, and a hand-computed case") {
  std::vector<std::int32_t> a, b, perm;
  for (int i = 0; i < 400; ++i) {
    a.push_back(i % 4);
    perm.push_back(7 - 2 * (i % 4));  // same partition, other label values
    b.push_back((i / 4) % 5);          // exactly independent of a
  }
  CHECK_NEAR(nmi(a, a), 1.0, 1e-12);
  CHECK_NEAR(nmi(a, perm), 1.0, 1e-12);
  CHECK_NEAR(nmi(a, b), 0.0, 1e-12);
  Rng rng(4);
  std::vector<std::int32_t> x(200000), y(200000);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = std::int32_t(uniformIndex(rng, 7));
    y[i] = std::int32_t(uniformIndex(rng, 50));
  }
  CHECK(nmi(x, y) < 0.005);
  // a = [0,0,1,1], b = [0,0,0,1]: I = ½ln(4/3) + ¼ln(2/3) + ¼ln2 = 0.2157615543,
  // H(a) = ln2 = 0.6931471806, H(b) = −(¾ln¾ + ¼ln¼) = 0.5623351446,
  // NMI = I / ((H(a) + H(b)) / 2) = 0.3437110184854508 (= sklearn's normalized_mutual_info_score).
  CHECK_NEAR(nmi({0, 0, 1, 1}, {0, 0, 0, 1}), 0.3437110184854508, 1e-12);
  // scikit-learn's limit cases: both constant → 1, one constant → 0.
  CHECK_EQ(nmi({3, 3, 3}, {1, 1, 1}), 1.0);
  CHECK_EQ(nmi({3, 3, 3}, {1, 2, 1}), 0.0);
  CHECK_THROWS_WITH(nmi({1, 2}, {1}), "different lengths");
}

TEST_CASE("majority mapping: ties to the smallest class, empty clusters to class 0") {
  // cluster 0: truth {1, 1, 2} → 1; cluster 1: {0, 2, 2, 0} tie → 0; cluster 2: no point → 0;
  // cluster 3: {2} → 2; cluster 4: {2, 1} tie → 1.
  const std::vector<std::int32_t> clusters = {0, 0, 0, 1, 1, 1, 1, 3, 4, 4};
  const std::vector<std::int32_t> truth = {1, 1, 2, 0, 2, 2, 0, 2, 2, 1};
  const std::vector<int> map = majorityMapping(clusters.data(), truth.data(), 10, 5, 3);
  CHECK(map == std::vector<int>({1, 0, 0, 2, 1}));
  const std::vector<std::int32_t> outside = {5};
  CHECK_THROWS_WITH(majorityMapping(outside.data(), truth.data(), 1, 5, 3), "cluster id 5 at point 0");
}

TEST_CASE("cluster entropy (natural log) and size statistics") {
  // cluster 0 pure, cluster 1 half/half, cluster 2 empty, cluster 3 one third / two thirds.
  const std::vector<std::int32_t> clusters = {0, 0, 0, 1, 1, 3, 3, 3};
  const std::vector<std::int32_t> truth = {2, 2, 2, 0, 1, 1, 0, 0};
  const ClusterStatistics s = clusterStatistics(ContingencyTable(clusters.data(), truth.data(), 8, 4, 3));
  CHECK_EQ(s.entropy[0], 0.0);
  CHECK_NEAR(s.entropy[1], std::log(2.0), 1e-15);
  CHECK(std::isnan(s.entropy[2]));
  const double h3 = -(1.0 / 3 * std::log(1.0 / 3) + 2.0 / 3 * std::log(2.0 / 3));
  CHECK_NEAR(s.entropy[3], h3, 1e-15);
  CHECK_NEAR(s.meanEntropy, (0 + std::log(2.0) + h3) / 3, 1e-15);
  CHECK(s.sizes == std::vector<std::int64_t>({3, 2, 0, 3}));
  CHECK_EQ(s.empty, 1);
  CHECK_EQ(s.nonEmpty, 3);
  CHECK_EQ(s.smallest, std::int64_t(2));
  CHECK_EQ(s.largest, std::int64_t(3));
  CHECK_EQ(s.medianSize, 3.0);
  CHECK_NEAR(s.meanSize, 8.0 / 3, 1e-15);
}

TEST_CASE("class-balanced subsample: smallest present class size per class") {
  std::vector<std::int32_t> truth;
  for (int i = 0; i < 10; ++i) truth.push_back(0);
  for (int i = 0; i < 3; ++i) truth.push_back(1);
  for (int i = 0; i < 7; ++i) truth.push_back(3);  // class 2 absent: not a "smallest class" of 0
  Rng rng(1), again(1);
  const std::vector<std::int64_t> s = classBalancedSample(truth.data(), 20, 4, rng);
  CHECK_EQ(s.size(), std::size_t(9));
  CHECK_EQ(std::set<std::int64_t>(s.begin(), s.end()).size(), std::size_t(9));
  int perClass[4] = {};
  for (std::int64_t i : s) ++perClass[truth[i]];
  CHECK(perClass[0] == 3 && perClass[1] == 3 && perClass[2] == 0 && perClass[3] == 3);
  CHECK(classBalancedSample(truth.data(), 20, 4, again) == s);
}

TEST_CASE("class schemas: built-ins, JSON, errors") {
  const ClassSchema u = ClassSchema::urb3dcd();
  CHECK_EQ(u.size(), 7);
  CHECK_EQ(u.names[6], std::string("Mobile objects"));
  CHECK_EQ(ClassSchema::ahn().names[3], std::string("New clutter"));
  CHECK_EQ(ClassSchema::builtin("ahn").size(), 4);
  CHECK_THROWS_WITH(ClassSchema::builtin("kitti"), "built-in: urb3dcd, ahn");
  const ClassSchema back = ClassSchema::fromJson(u.toJson());
  CHECK(back.ids == u.ids && back.names == u.names && back.name == u.name);
  const ClassSchema custom = ClassSchema::fromJson(nlohmann::json::parse(
      R"({"name": "mine", "classes": [{"id": 0, "name": "Same"}, {"id": 5, "name": "Up"}, {"id": 9, "name": "Down"}]})"));
  CHECK_EQ(custom.indexOf(9), 2);
  CHECK_EQ(custom.indexOf(1), -1);
  CHECK_EQ(custom.idList(), std::string("0, 5, 9"));
  CHECK_THROWS_WITH(ClassSchema::fromJson(nlohmann::json::parse(
      R"({"classes": [{"id": 1, "name": "a"}, {"id": 1, "name": "b"}]})"), "my.json"),
      "my.json: classes[1].id: 1 appears twice");
  CHECK_THROWS_WITH(ClassSchema::fromJson(nlohmann::json::parse(R"({"classes": [{"id": 1}]})")),
                    "classes[0].name");
  CHECK_THROWS_WITH(ClassSchema::load("/nonexistent/schema.json"), "unknown class schema");
  // Fields of another JSON type: one clean error, never nlohmann's exception.
  CHECK_THROWS_WITH(ClassSchema::fromJson(nlohmann::json::parse(R"({"name": 5, "classes": [{"id": 1, "name": "a"}]})"), "my.json"),
                    "my.json: name: expected a string");
  {  // a number too big for a double: JSON's out_of_range, one error naming the file
    const std::string huge = test::tempDir() + "/huge-schema.json";
    { std::ofstream(huge) << R"({"classes": [{"id": 6353e63033, "name": "a"}]})"; }
    CHECK_THROWS_WITH(ClassSchema::fromJsonFile(huge), "huge-schema.json: not valid JSON");
  }
  const std::string path = test::tempDir() + "/schema.json";
  { std::ofstream(path) << custom.toJson().dump(); }
  CHECK(ClassSchema::load(path).ids == custom.ids);
}

TEST_CASE("evaluateClustering: report table and JSON that parses back") {
  // Custom ids {0, 5, 9}; clusters 0 → "Same", 1 → "Up" (one "Same" point in it), 3 → "Same";
  // cluster 2 empty → class index 0. "Down" (id 9) is in the truth of no point.
  const ClassSchema schema = ClassSchema::fromJson(nlohmann::json::parse(
      R"({"name": "mine", "classes": [{"id": 0, "name": "Same"}, {"id": 5, "name": "Up"}, {"id": 9, "name": "Down"}]})"));
  const std::vector<std::int32_t> clusters = {0, 0, 1, 1, 1, 3};
  const std::vector<std::int32_t> truth = {0, 0, 5, 5, 0, 0};
  EvalOptions o;
  o.classBalancedNmi = false;
  const EvalReport r = evaluateClustering(clusters, truth, schema, o);
  CHECK(r.mapping == std::vector<int>({0, 1, 0, 0}));
  CHECK_EQ(r.confusion.at(0, 1), std::int64_t(1));
  CHECK_NEAR(r.metrics.iou[1], 2.0 / 3, 1e-15);
  CHECK_NEAR(r.metrics.mIoUChange, (2.0 / 3 + 0) / 2, 1e-15);
  CHECK_NEAR(r.metrics.overallAccuracy, 5.0 / 6, 1e-15);
  CHECK_EQ(r.clusters.empty, 1);
  const std::string table = r.table();
  CHECK(table.find("Same") != std::string::npos && table.find("mIoU_ch 33.33%") != std::string::npos);
  CHECK(table.find("—") != std::string::npos);  // recall of "Down": no support

  const nlohmann::json j = nlohmann::json::parse(r.toJson().dump());
  CHECK_NEAR(j["mIoU_ch"].get<double>(), r.metrics.mIoUChange, 1e-15);
  CHECK_NEAR(j["OA"].get<double>(), 5.0 / 6, 1e-15);
  CHECK_EQ(j["classes"][1]["id"].get<int>(), 5);
  CHECK_EQ(j["classes"][1]["name"].get<std::string>(), std::string("Up"));
  CHECK(j["classes"][2]["recall"].is_null());
  CHECK(j["mapping"]["class_id"] == nlohmann::json({0, 5, 0, 0}));
  CHECK_EQ(j["confusion"]["counts"][0][1].get<std::int64_t>(), std::int64_t(1));
  CHECK_NEAR(j["nmi"]["value"].get<double>(), r.nmi, 1e-15);
  CHECK(ClassSchema::fromJson(j["schema"]).ids == schema.ids);

  o.classBalancedNmi = true;  // smallest class "Up" has 2 points → 2 + 2 points
  CHECK_EQ(evaluateClustering(clusters, truth, schema, o).nmiPoints, std::int64_t(4));
  o.mapping = {5, 5, 0, 0};  // a given mapping (ids)
  const EvalReport given = evaluateClustering(clusters, truth, schema, o);
  CHECK(!given.majorityMapping);
  CHECK_EQ(given.confusion.at(0, 1), std::int64_t(3));  // clusters 0 (2 "Same") and 1 (1 "Same") → "Up"
  CHECK_THROWS_WITH(evaluateClustering(clusters, {0, 0, 5, 3, 0, 0}, schema),
                    "label 3 at point 3 is not a class of schema 'mine' (ids 0, 5, 9)");
  CHECK_THROWS_WITH(evaluateClustering(clusters, {0}, schema), "6 predicted points but 1");
}
