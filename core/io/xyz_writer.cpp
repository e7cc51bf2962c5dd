// writeXyz: a header line of column names (x y z, then the attribute names, when
// options.xyzHeader), then one row per point, written in blocks through an AtomicFile.
// Coordinates use textfmt::CoordinateFormat (readable decimals, exact for float32 data);
// attributes their own type's digits. A ".csv" file with the default space separator gets commas:
// that is what the extension promises.
#include "common/atomic_file.h"
#include "common/error.h"
#include "io/text_format.h"
#include "io/xyz.h"

namespace dc3dcd {

void writeXyz(const PointCloud& cloud, const std::string& path, const WriteOptions& options,
              Progress& progress) {
  char sep = options.xyzSeparator;
  if (sep != ' ' && sep != '\t' && sep != ',' && sep != ';')
    throw UsageError(path + ": the XYZ column separator must be a space, a tab, ',' or ';'");
  if (sep == ' ' && lowerExtension(path) == ".csv") sep = ',';
  const textfmt::CoordinateFormat coords(cloud, /*shortestDoubles=*/false);
  AtomicFile file(path);
  std::ostream& out = file.stream();
  std::string text;
  if (options.xyzHeader) {
    text = std::string("x") + sep + "y" + sep + "z";
    for (const auto& a : cloud.attributes()) text += sep + textfmt::tokenName(a.name());
    text += '\n';
  }
  const Eigen::Vector3d& o = cloud.origin();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float* p = cloud.positions() + 3 * i;
    for (int d = 0; d < 3; ++d) {
      if (d) text += sep;
      coords.append(text, o[d] + double(p[d]), d);
    }
    for (const auto& a : cloud.attributes()) {
      text += sep;
      textfmt::appendValue(text, a, i);
    }
    text += '\n';
    if (text.size() > (std::size_t(1) << 20)) {
      out.write(text.data(), std::streamsize(text.size()));
      if (!out) throwFileError(path, "write failed (disk full?)");
      text.clear();
      progress.checkCancel();
      progress.report(double(i + 1) / double(cloud.size()), "writing " + path);
    }
  }
  out.write(text.data(), std::streamsize(text.size()));
  file.commit();
  progress.report(1.0, "wrote " + path);
}

}  // namespace dc3dcd
