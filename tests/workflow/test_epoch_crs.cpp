// loadEpochPair checks the epochs' CRSs before they share an origin (io/crs.h reconcileEpochCrs):
// the Toronto pair (EPSG:26917 both) loads; PDAL's ten points in NAD83 / UTM 16N against WGS 84 /
// UTM 17N are refused, or reprojected with reprojectEpoch2 (PROJ) onto the same ground.
#include "common/error.h"
#include "io/crs.h"
#include "testing.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;

TEST_CASE("loadEpochPair: same CRS loads, different CRSs refused or reprojected") {
  const std::string real = test::sharedDir() + "/data/real/toronto-ttp/", io = test::sharedDir() + "/data/io/";
  const EpochPair ttp = loadEpochPair(real + "ttp_2015.las", real + "ttp_2023.las");
  CHECK_EQ(ttp.epoch2().header().crs, std::string("EPSG:26917"));
  const std::string utm17 = io + "pdal__test_utm17.las", utm16 = io + "pdal__test_utm16.las";
  CHECK_THROWS_WITH(loadEpochPair(utm17, utm16), "in EPSG:26916: the epochs must share one CRS");
  if (!projAvailable()) {
    CHECK_THROWS_WITH(loadEpochPair(utm17, utm16, noProgress(), true), "PROJ");
    return;
  }
  const EpochPair p = loadEpochPair(utm17, utm16, noProgress(), true);
  double worst = 0;
  for (std::size_t i = 0; i < p.epoch1().size(); ++i)
    worst = std::max(worst, (p.epoch2().position(i) - p.epoch1().position(i)).norm());
  CHECK(worst < 0.05);
  CHECK_EQ(p.epoch2().header().crs, p.epoch1().header().crs);
}
