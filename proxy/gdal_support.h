// GDAL shared by the stages that read or write through it (map footprints here, DSM rasters
// in heights/): one registration, GDAL's messages captured for the Error thrown (naming the
// file) instead of printed, and a spatial reference's name.
#pragma once

#include <cpl_error.h>
#include <gdal.h>
#include <ogr_srs_api.h>

#include <mutex>
#include <string>

namespace offsite {

// While alive: GDAL's drivers registered (once) and its messages kept for LastMessage(), not
// printed to stderr.
class QuietGdal {
 public:
  QuietGdal() {
    static std::once_flag once;
    std::call_once(once, [] { GDALAllRegister(); });
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietGdal() { CPLPopErrorHandler(); }
  QuietGdal(const QuietGdal&) = delete;
  QuietGdal& operator=(const QuietGdal&) = delete;
  static std::string LastMessage() {
    const char* m = CPLGetLastErrorMsg();
    return m && *m ? m : "no message from GDAL";
  }
};

// "EPSG:4326" when the spatial reference has an authority code, else its WKT2.
std::string SrsName(OGRSpatialReferenceH srs);

}  // namespace offsite
