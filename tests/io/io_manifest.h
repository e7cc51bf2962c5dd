// The shared/data/io manifest (MANIFEST.tsv: one row per file written by other software, columns
// named by its header line), read by the LAS, PLY and XYZ tests.
#pragma once

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "testing.h"

namespace iotest {

using ManifestRow = std::map<std::string, std::string>;

inline std::string ioDir() { return dc3dcd::test::sharedDir() + "/data/io/"; }

// Rows whose `format` column is `format` ("LAS", "PLY"). No manifest (../shared absent): the case
// is skipped, never passed by a loop over nothing; a manifest without such rows: a failure.
inline std::vector<ManifestRow> manifest(const std::string& format) {
  std::ifstream in(ioDir() + "MANIFEST.tsv");
  if (!in) SKIP("no " + ioDir() + "MANIFEST.tsv (the shared test data beside the clone)");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> columns;
  {
    std::stringstream s(line);
    std::string c;
    while (std::getline(s, c, '\t')) columns.push_back(c);
  }
  std::vector<ManifestRow> rows;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string c;
    ManifestRow row;
    for (std::size_t k = 0; k < columns.size() && std::getline(s, c, '\t'); ++k) row[columns[k]] = c;
    if (row["format"] == format) rows.push_back(row);
  }
  if (rows.empty()) dc3dcd::test::recordFailure(__FILE__, __LINE__, "MANIFEST.tsv has no " + format + " row");
  return rows;
}

}  // namespace iotest
