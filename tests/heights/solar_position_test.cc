// NOAA's solar position algorithm against published values: the worked example of NREL's
// SPA paper (Reda & Andreas 2004), rows of the reference table NREL's spa.c produces for
// four cities (1000 mbar, 10 C, Delta T = 0), and Meeus' worked examples for the Julian day,
// the declination and the equation of time.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/error.h"
#include "heights/solar_position.h"

namespace offsite {
namespace {

UtcDateTime At(const std::string& date, const std::string& time) {
  return WithUtcTime(ParseUtcDate(date), time);
}

TEST(SolarPosition, JulianDayMatchesMeeus) {
  // Meeus, Example 7.a: 1957 October 4.81 = JD 2436116.31; J2000.0 = 2000 Jan 1.5.
  UtcDateTime t = ParseUtcDate("1957-10-04");
  t = AddMinutes(t, 0.81 * 1440.0);
  EXPECT_NEAR(JulianDay(t), 2436116.31, 1e-6);
  EXPECT_NEAR(JulianDay(At("2000-01-01", "12:00")), 2451545.0, 1e-9);
  // 1987 June 19.5 = 2446966.0 (Meeus, Table 7.a).
  EXPECT_NEAR(JulianDay(At("1987-06-19", "12:00")), 2446966.0, 1e-9);
}

TEST(SolarPosition, DeclinationAndEquationOfTimeMatchMeeus) {
  // Meeus, Example 25.a (1992 Oct 13.0): apparent declination -7.78507 deg, apparent right
  // ascension 198.38083 deg; Example 28.a: equation of time +13 min 42.6 s.
  const SolarPosition s = ComputeSolarPosition(ParseUtcDate("1992-10-13"), 0.0, 0.0);
  EXPECT_NEAR(s.declination_deg, -7.78507, 0.01);
  EXPECT_NEAR(s.right_ascension_deg, 198.38083, 0.01);
  EXPECT_NEAR(s.equation_of_time_min, 13.0 + 42.6 / 60.0, 0.05);
  EXPECT_NEAR(s.earth_sun_distance_au, 0.99766, 1e-4);  // Example 25.a: R = 0.99766 AU
}

TEST(SolarPosition, SpaPaperExample) {
  // Reda & Andreas, "Solar position algorithm for solar radiation applications" (NREL 2004):
  // 2003-10-17 12:30:30 local (UTC-7), 39.742476 N, 105.1786 W: topocentric zenith
  // 50.11162 deg (refraction at 820 mbar, 11 C), azimuth 194.34024 deg.
  const SolarPosition s = ComputeSolarPosition(At("2003-10-17", "19:30:30"), 39.742476, -105.1786);
  EXPECT_NEAR(s.zenith_deg, 50.11162, 0.05);
  EXPECT_NEAR(s.azimuth_deg, 194.34024, 0.05);
}

struct Reference {
  const char* date;
  const char* time_utc;
  double lat_deg, lon_deg;
  double azimuth_deg, zenith_deg;  // NREL spa.c reference output (refraction included)
};

TEST(SolarPosition, NrelSpaReferenceTable) {
  const Reference kRows[] = {
      // Auckland, NZ
      {"2010-03-15", "00:30", -36.840556, 174.74, 0.047502, 34.572436},
      {"2010-03-15", "03:30", -36.840556, 174.74, 299.087594, 53.909325},
      {"2010-06-15", "00:30", -36.840556, 174.74, 357.723597, 60.142480},
      {"2010-09-15", "21:30", -36.840556, 174.74, 53.647771, 55.296815},
      {"2010-12-15", "03:30", -36.840556, 174.74, 274.070527, 43.612177},
      // Brasilia, BR
      {"2010-03-15", "12:30", -15.793889, -47.882778, 76.249630, 44.139862},
      {"2010-06-15", "15:30", -15.793889, -47.882778, 353.486073, 39.348829},
      {"2010-09-15", "18:30", -15.793889, -47.882778, 285.832743, 53.575069},
      {"2010-12-15", "15:30", -15.793889, -47.882778, 215.325977, 9.278971},
      // Longyearbyen, NO (midnight sun in June)
      {"2010-06-15", "00:30", 78.22, 15.65, 21.613694, 77.537134},
      {"2010-06-15", "12:30", 78.22, 15.65, 205.702181, 55.921375},
      {"2010-03-15", "12:30", 78.22, 15.65, 201.172973, 80.964845},
      // Singapore, SG
      {"2010-03-15", "03:30", 1.283333, 103.833333, 97.647061, 26.147108},
      {"2010-06-15", "06:30", 1.283333, 103.833333, 318.535156, 30.140031},
      {"2010-12-15", "03:30", 1.283333, 103.833333, 139.765747, 32.808439},
  };
  for (const Reference& r : kRows) {
    SCOPED_TRACE(std::string(r.date) + " " + r.time_utc + " lat " + std::to_string(r.lat_deg));
    const SolarPosition s = ComputeSolarPosition(At(r.date, r.time_utc), r.lat_deg, r.lon_deg);
    EXPECT_NEAR(s.zenith_deg, r.zenith_deg, 0.1);
    EXPECT_NEAR(WrapDeg180(s.azimuth_deg - r.azimuth_deg), 0.0, 0.1);
    // Away from the horizon NOAA and SPA agree much better than the 0.1 deg asked for.
    if (r.zenith_deg < 75) {
      EXPECT_NEAR(s.zenith_deg, r.zenith_deg, 0.02);
      EXPECT_NEAR(WrapDeg180(s.azimuth_deg - r.azimuth_deg), 0.0, 0.03);
    }
  }
}

TEST(SolarPosition, RefractionIsStandard) {
  EXPECT_DOUBLE_EQ(AtmosphericRefractionDeg(89.0), 0.0);
  // About 34 arc minutes at the horizon, about 1 arc minute at 45 deg.
  EXPECT_NEAR(AtmosphericRefractionDeg(0.0), 1735.0 / 3600.0, 1e-12);
  EXPECT_NEAR(AtmosphericRefractionDeg(45.0) * 60.0, 0.97, 0.02);
}

TEST(SolarPosition, DatesParseAndNormalise) {
  const UtcDateTime t = AddMinutes(At("2019-12-31", "23:30"), 45.0);
  EXPECT_EQ(t.year, 2020);
  EXPECT_EQ(t.month, 1);
  EXPECT_EQ(t.day, 1);
  EXPECT_EQ(t.hour, 0);
  EXPECT_EQ(t.minute, 15);
  EXPECT_EQ(AddMinutes(At("2020-03-01", "00:10"), -20.0).day, 29);  // leap year
  EXPECT_EQ(At("2021-07-04", "09:05:30").ToString(), "2021-07-04T09:05:30Z");
  EXPECT_THROW(ParseUtcDate("2021-02-29"), Error);
  EXPECT_THROW(ParseUtcDate("2021-13-01"), Error);
  EXPECT_THROW(ParseUtcDate("21-01-01"), Error);
  EXPECT_THROW(WithUtcTime(ParseUtcDate("2021-01-01"), "24:00"), Error);
  EXPECT_THROW(WithUtcTime(ParseUtcDate("2021-01-01"), "noon"), Error);
  EXPECT_THROW(ComputeSolarPosition(ParseUtcDate("2021-01-01"), 91.0, 0.0), Error);
}

TEST(SolarPosition, SolveForShadowAzimuthRecoversTime) {
  // Atlanta, 2019-05-20 16:05 UTC: compute the sun, then find that time from the shadow.
  const double lat = 33.65, lon = -84.42;
  const UtcDateTime truth = At("2019-05-20", "16:05");
  const SolarPosition s = ComputeSolarPosition(truth, lat, lon);
  ASSERT_GT(s.elevation_deg, 30.0);
  const SunSearchResult r =
      SolveSunForShadowAzimuth(ParseUtcDate("2019-05-20"), lat, lon, s.azimuth_deg + 180.0);
  ASSERT_EQ(r.solutions.size(), 1u);
  EXPECT_NEAR((JulianDay(r.chosen.time) - JulianDay(truth)) * 1440.0, 0.0, 0.05);  // minutes
  EXPECT_NEAR(r.chosen.sun.elevation_deg, s.elevation_deg, 1e-3);
  EXPECT_NEAR(r.sun_azimuth_deg, s.azimuth_deg, 1e-9);
  EXPECT_NEAR(WrapDeg180(r.chosen.sun.azimuth_deg - s.azimuth_deg), 0.0, 1e-4);
}

TEST(SolarPosition, SolveUsesTheLocalSolarDay) {
  // Auckland (UTC+11.6 solar): the morning sun of 2010-09-16 local is on 2010-09-15 UTC.
  const SolarPosition s = ComputeSolarPosition(At("2010-09-15", "21:30"), -36.840556, 174.74);
  const SunSearchResult r = SolveSunForShadowAzimuth(ParseUtcDate("2010-09-16"), -36.840556,
                                                     174.74, s.azimuth_deg + 180.0);
  EXPECT_EQ(r.chosen.time.day, 15);
  EXPECT_EQ(r.chosen.time.hour, 21);
  EXPECT_NEAR(r.chosen.sun.elevation_deg, s.elevation_deg, 0.5);  // one day later
}

TEST(SolarPosition, SolveFailsClearlyWhenTheSunNeverGetsThere) {
  // Mid-latitude north in December: the sun stays in the south (about 120..240 deg), so a
  // shadow pointing south (sun in the north) is impossible.
  try {
    SolveSunForShadowAzimuth(ParseUtcDate("2020-12-21"), 40.0, -75.0, 180.0);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("never reaches azimuth"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("2020-12-21"), std::string::npos) << e.what();
  }
  // Polar night: the sun never rises.
  try {
    SolveSunForShadowAzimuth(ParseUtcDate("2010-12-15"), 78.22, 15.65, 0.0);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not rise"), std::string::npos) << e.what();
  }
}

TEST(SolarPosition, TropicsCanGiveTwoTimes) {
  // Singapore in June: the sun passes north of the zenith; every solution found must have
  // the asked azimuth with the sun up.
  const SunSearchResult r =
      SolveSunForShadowAzimuth(ParseUtcDate("2010-06-15"), 1.283333, 103.833333, 240.0);
  ASSERT_GE(r.solutions.size(), 1u);
  for (const SunSolution& s : r.solutions) {
    EXPECT_NEAR(WrapDeg180(s.sun.azimuth_deg - 60.0), 0.0, 1e-3);
    EXPECT_GT(s.sun.elevation_deg, 0.0);
  }
}

}  // namespace
}  // namespace offsite
