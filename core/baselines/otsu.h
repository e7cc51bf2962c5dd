// Otsu's threshold (Otsu 1979) of a distance array, and the binary changed / unchanged map it
// gives: the paper binarises C2C distances this way to get y_sim for DC3DCD-V2 (its
// `pointCloud1_C2C_Otsu.ply`, field `C2C_label`, computed outside the reference repository;
// reference-method.md §4.7). We follow scikit-image's threshold_otsu, the likely tool: a histogram
// of `bins` equal bins over [min, max] of the finite values, the split after bin k that maximises
// the between-class variance (first maximum on ties), threshold = centre of bin k; changed =
// value > threshold.
#pragma once

#include <cstdint>
#include <vector>

#include "cloud/point_cloud.h"

namespace dc3dcd {

namespace attr {
inline constexpr const char* C2COtsuChanged = "c2c_otsu_changed";
}  // namespace attr

// Index k maximising w0·w1·(μ0 − μ1)² for the classes bins [0, k] and [k+1, end), with bin
// values = bin indices (scale-free). Throws Error for an empty or all-zero histogram; a histogram
// with one non-empty bin returns the last bin (nothing above it).
std::size_t otsuBin(const std::vector<double>& histogram);

// Threshold over the finite values (NaN and ±inf are ignored, as "no data"). When all finite
// values are equal, returns that value (nothing is "changed"). Throws Error when there is no
// finite value, or bins < 2.
double otsuThreshold(const std::vector<float>& values, std::size_t bins = 256);

// 1 where value > threshold, 0 elsewhere (NaN → 0: no data is not evidence of change).
std::vector<std::uint8_t> changedAbove(const std::vector<float>& values, double threshold);

// Adds the uint8 channel `c2c_otsu_changed`. Throws Error on a size mismatch.
void addOtsuChangedChannel(PointCloud& cloud, const std::vector<std::uint8_t>& changed);

}  // namespace dc3dcd
