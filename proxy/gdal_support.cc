#include "proxy/gdal_support.h"

#include <cpl_conv.h>
#include <fmt/format.h>

namespace offsite {

// "EPSG:4326" when the spatial reference has an authority code, else its WKT2.
std::string SrsName(OGRSpatialReferenceH srs) {
  const char* auth = OSRGetAuthorityName(srs, nullptr);
  const char* code = OSRGetAuthorityCode(srs, nullptr);
  if (auth && code) return fmt::format("{}:{}", auth, code);
  char* wkt = nullptr;
  const char* opts[] = {"FORMAT=WKT2_2019", nullptr};
  std::string s;
  if (OSRExportToWktEx(srs, &wkt, opts) == OGRERR_NONE && wkt) s = wkt;
  CPLFree(wkt);
  return s;
}

}  // namespace offsite
