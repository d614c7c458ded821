// The sun's position in the sky: NOAA's solar position algorithm (the NOAA Global Monitoring
// Laboratory's solar calculator spreadsheet, after Meeus, "Astronomical Algorithms"): Julian
// day, geometric mean longitude and anomaly, equation of centre, apparent longitude,
// corrected obliquity, declination, equation of time, true solar time, hour angle, zenith,
// refraction-corrected elevation and azimuth (clockwise from north). Accurate to about
// 0.01 deg for dates between 1800 and 2200 away from the horizon (UT used for TT: the
// difference, Delta T of about a minute, moves the sun by < 0.001 deg).
//
// The paper (Sec. 3.1) finds the sun's elevation from the shadows' azimuth: on a given date
// and place the sun reaches a given azimuth once (or, in the tropics, possibly twice) while
// it is up. SolveSunForShadowAzimuth searches that time.
#pragma once

#include <string>
#include <vector>

#include "core/json_io.h"

namespace offsite {

// A UTC instant on the proleptic Gregorian calendar.
struct UtcDateTime {
  int year = 2000, month = 1, day = 1;
  int hour = 0, minute = 0;
  double second = 0;

  // Minutes since 00:00 UTC of (year, month, day).
  double MinutesOfDay() const { return hour * 60.0 + minute + second / 60.0; }
  // "YYYY-MM-DDTHH:MM:SSZ" (seconds rounded to whole seconds).
  std::string ToString() const;
};

// "YYYY-MM-DD" -> date at 00:00 UTC. Throws naming the text when it is not a valid date.
UtcDateTime ParseUtcDate(const std::string& text);
// Sets hour/minute/second from "HH:MM" or "HH:MM:SS". Throws naming the text when invalid.
UtcDateTime WithUtcTime(const UtcDateTime& date, const std::string& hh_mm);
// The date plus `minutes` (may be negative or beyond a day), normalised over day/month/year.
UtcDateTime AddMinutes(const UtcDateTime& date, double minutes);

// Julian day (JD, days since -4712-01-01 12:00) of a UTC instant (Meeus, ch. 7).
double JulianDay(const UtcDateTime& t);

// NOAA's refraction correction, degrees, for a geometric (airless) elevation in degrees.
double AtmosphericRefractionDeg(double geometric_elevation_deg);

struct SolarPosition {
  double julian_day = 0;
  double julian_century = 0;          // centuries since J2000.0
  double declination_deg = 0;
  double right_ascension_deg = 0;     // apparent, [0, 360)
  double equation_of_time_min = 0;    // minutes, apparent minus mean solar time
  double hour_angle_deg = 0;          // (-180, 180], negative before solar noon
  double geometric_elevation_deg = 0; // without refraction
  double refraction_deg = 0;
  double elevation_deg = 0;           // refraction corrected (what a camera sees)
  double zenith_deg = 0;              // 90 - elevation_deg
  double azimuth_deg = 0;             // [0, 360), clockwise from true north
  double earth_sun_distance_au = 0;
};

// The sun at `t` seen from latitude `lat_deg` (north positive), longitude `lon_deg` (east
// positive). Throws on non-finite or out-of-range coordinates.
SolarPosition ComputeSolarPosition(const UtcDateTime& t, double lat_deg, double lon_deg);

struct SunSearchOptions {
  double step_min = 2.0;                 // minutes between scanned samples
  double min_elevation_deg = 0.0;        // degrees; the sun counts as up above this
  double tolerance_deg = 1e-5;           // degrees of azimuth at which bisection stops
  // When the sun reaches the azimuth twice (tropics), the solution nearest this local
  // mean solar time is taken (hours; 10.5 = the usual morning pass of sun-synchronous
  // imaging satellites). Both are reported.
  double preferred_local_solar_time_h = 10.5;

  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("step_min", s.step_min);
    v("min_elevation_deg", s.min_elevation_deg);
    v("tolerance_deg", s.tolerance_deg);
    v("preferred_local_solar_time_h", s.preferred_local_solar_time_h);
  }
  bool Check() const;
  static SunSearchOptions FromJson(const Json& j, const std::string& context,
                                   const SunSearchOptions& defaults);
  Json ToJson() const;
};

struct SunSolution {
  UtcDateTime time;           // UTC
  SolarPosition sun;
  double local_mean_solar_time_h = 0;  // UTC + lon / 15, hours in [0, 24)
};

struct SunSearchResult {
  double shadow_azimuth_deg = 0;  // as asked, [0, 360)
  double sun_azimuth_deg = 0;     // shadow azimuth + 180
  SunSolution chosen;
  std::vector<SunSolution> solutions;  // every time of that day with that azimuth, sun up
  // What the sun did while up (for messages and reports).
  double max_elevation_deg = 0;
  int samples_up = 0;
};

// The time on local solar day `date` (the 24 h centred on solar noon at lon_deg) when the
// sun's azimuth is shadow_azimuth_deg + 180 (a shadow points away from the sun) with the sun
// above options.min_elevation_deg, and the sun's elevation then. Throws offsite::Error when
// the sun never reaches that azimuth while up (naming date, place and the azimuths the sun
// does take), or never rises.
SunSearchResult SolveSunForShadowAzimuth(const UtcDateTime& date, double lat_deg, double lon_deg,
                                         double shadow_azimuth_deg,
                                         const SunSearchOptions& options = {});

// Wraps an angle in degrees to [0, 360).
double WrapDeg360(double deg);
// Wraps an angle difference in degrees to (-180, 180].
double WrapDeg180(double deg);

}  // namespace offsite
