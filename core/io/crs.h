// Coordinate reference systems of the epochs: are two the same, what to call one in a message,
// reprojecting a cloud, the WKT of an EPSG code. A CRS is the string SourceHeader::crs holds: WKT
// (1 or 2) or "EPSG:<code>[+<vertical code>]" from GeoTIFF keys.
//
// PROJ is optional twice over: at build time (pkg-config proj, for its header) and at run time:
// libproj is opened (dlopen) on the first call that needs it, never at start-up — linking it
// would load some 40 libraries into every command, `info` included. Equal strings and equal EPSG
// codes are decided without it.
#pragma once

#include <string>

#include "cloud/point_cloud.h"

namespace dc3dcd {

enum class CrsMatch {
  Same,        // identical, or equivalent by EPSG code or by PROJ
  Unknown,     // one (or both) gives no CRS, or one that cannot be compared
  Different,
};

struct CrsComparison {
  CrsMatch match = CrsMatch::Unknown;
  std::string note;  // why, for a message: "no PROJ to compare WKT", "vertical CRS only in epoch 1"
};

// Compares without PROJ when the strings or the EPSG codes settle it; else with PROJ when it can
// be loaded (equivalent except the axis order of geographic CRSs); else Different, with a note.
CrsComparison compareCrs(const std::string& a, const std::string& b);

// A short name for messages: "EPSG:26917", or a WKT's own name and code
// ("NAD83 / UTM zone 17N (EPSG:26917)"), or "(none)".
std::string crsDisplayName(const std::string& crs);

// The EPSG code a CRS string states ("EPSG:26917" -> 26917, a WKT's closing AUTHORITY/ID), or 0.
// The vertical part of "EPSG:h+v" is not the code.
int crsEpsgCode(const std::string& crs);

// Whether libproj could be loaded (tries once).
bool projAvailable();

// Transforms every point of `cloud` from `from` to `to` (east/north axis order, heights included
// when both CRSs have a vertical part). `what` names the cloud in errors. Throws Error when PROJ
// is not available, a CRS is not understood or a point cannot be transformed. The cloud's origin
// is reset near the new coordinates; its header then states `to`.
void reprojectCloud(PointCloud& cloud, const std::string& from, const std::string& to,
                    const std::string& what);

// After reprojecting a cloud into the CRS of `from`: its header takes from `from` the CRS, its
// projection VLRs (GeoTIFF keys, WKT) and the WKT bit, and the scale/offset, so that the cloud
// written back states the CRS its coordinates are in.
void adoptCrsOf(SourceHeader& header, const SourceHeader& from);

// The CRS check of an epoch pair, before the pair shares an origin: both without a CRS -> nothing;
// the same -> nothing (a note, e.g. a vertical CRS on one side only, is a warning); one missing or
// not comparable -> a warning, assumed the same; different -> Error naming both files and CRSs,
// or, with `reproject`, epoch 2 transformed into epoch 1's CRS (PROJ) and its header adopting
// epoch 1's CRS (adoptCrsOf).
void reconcileEpochCrs(PointCloud& epoch1, PointCloud& epoch2, const std::string& path1,
                       const std::string& path2, bool reproject);

// The WKT (WKT1, as GDAL and PDAL write it into LAS) of an "EPSG:..." CRS; empty when PROJ is
// not available or does not know the code.
std::string wktOfCrs(const std::string& crs);

}  // namespace dc3dcd
