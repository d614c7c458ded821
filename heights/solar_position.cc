#include "heights/solar_position.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace offsite {

namespace {

constexpr double kPi = 3.14159265358979323846;
double Rad(double deg) { return deg * kPi / 180.0; }
double Deg(double rad) { return rad * 180.0 / kPi; }

bool IsLeapYear(int y) { return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0; }
int DaysInMonth(int y, int m) {
  static const int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return m == 2 && IsLeapYear(y) ? 29 : kDays[m - 1];
}

// Julian day number at 00:00 UTC of a Gregorian date (Meeus 7.1).
double JulianDayAt0h(int year, int month, int day) {
  int y = year, m = month;
  if (m <= 2) {
    y -= 1;
    m += 12;
  }
  const int a = static_cast<int>(std::floor(y / 100.0));
  const int b = 2 - a + static_cast<int>(std::floor(a / 4.0));
  return std::floor(365.25 * (y + 4716)) + std::floor(30.6001 * (m + 1)) + day + b - 1524.5;
}

// Gregorian date of a Julian day at 0h (Meeus 7, inverse).
void DateFromJulianDay(double jd0, int* year, int* month, int* day) {
  const double jd = jd0 + 0.5;
  const double z = std::floor(jd);
  const double alpha = std::floor((z - 1867216.25) / 36524.25);
  const double a = z + 1 + alpha - std::floor(alpha / 4);
  const double b = a + 1524;
  const double c = std::floor((b - 122.1) / 365.25);
  const double d = std::floor(365.25 * c);
  const double e = std::floor((b - d) / 30.6001);
  *day = static_cast<int>(b - d - std::floor(30.6001 * e) + 1e-9);
  *month = static_cast<int>(e < 14 ? e - 1 : e - 13);
  *year = static_cast<int>(*month > 2 ? c - 4716 : c - 4715);
}

}  // namespace

double WrapDeg360(double deg) {
  double r = std::fmod(deg, 360.0);
  if (r < 0) r += 360.0;
  if (r >= 360.0) r -= 360.0;
  return r;
}

double WrapDeg180(double deg) {
  double r = WrapDeg360(deg);
  return r > 180.0 ? r - 360.0 : r;
}

std::string UtcDateTime::ToString() const {
  UtcDateTime t = AddMinutes(*this, 0.0);
  int sec = static_cast<int>(std::lround(t.second));
  if (sec >= 60) {
    t = AddMinutes(t, 1.0 - t.second / 60.0);  // carry the rounded minute
    sec = 0;
  }
  return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}Z", t.year, t.month, t.day, t.hour,
                     t.minute, sec);
}

UtcDateTime ParseUtcDate(const std::string& text) {
  int y = 0, m = 0, d = 0;
  char tail = 0;
  const int n = std::sscanf(text.c_str(), "%d-%d-%d%c", &y, &m, &d, &tail);
  OFFSITE_REQUIRE(n == 3 && text.size() == 10, "date '{}': expected YYYY-MM-DD", text);
  OFFSITE_REQUIRE(y >= 1000 && y <= 3000 && m >= 1 && m <= 12 && d >= 1 && d <= DaysInMonth(y, m),
                  "date '{}': no such day", text);
  UtcDateTime t;
  t.year = y;
  t.month = m;
  t.day = d;
  return t;
}

UtcDateTime WithUtcTime(const UtcDateTime& date, const std::string& hh_mm) {
  int h = -1, mi = -1;
  double s = 0;
  char tail = 0;
  int n = std::sscanf(hh_mm.c_str(), "%d:%d:%lf%c", &h, &mi, &s, &tail);
  if (n < 3) {
    s = 0;
    n = std::sscanf(hh_mm.c_str(), "%d:%d%c", &h, &mi, &tail);
    OFFSITE_REQUIRE(n == 2, "time '{}': expected HH:MM or HH:MM:SS (UTC)", hh_mm);
  } else {
    OFFSITE_REQUIRE(n == 3, "time '{}': expected HH:MM or HH:MM:SS (UTC)", hh_mm);
  }
  OFFSITE_REQUIRE(h >= 0 && h <= 23 && mi >= 0 && mi <= 59 && s >= 0 && s < 60,
                  "time '{}': out of range (UTC, 00:00 to 23:59:59)", hh_mm);
  UtcDateTime t = date;
  t.hour = h;
  t.minute = mi;
  t.second = s;
  return t;
}

UtcDateTime AddMinutes(const UtcDateTime& date, double minutes) {
  const double total = date.MinutesOfDay() + minutes;
  const double days = std::floor(total / 1440.0);
  double rest = total - days * 1440.0;  // [0, 1440)
  UtcDateTime out;
  DateFromJulianDay(JulianDayAt0h(date.year, date.month, date.day) + days, &out.year, &out.month,
                    &out.day);
  out.hour = static_cast<int>(std::floor(rest / 60.0));
  rest -= out.hour * 60.0;
  out.minute = static_cast<int>(std::floor(rest));
  out.second = (rest - out.minute) * 60.0;
  if (out.hour > 23) out.hour = 23;  // guards rounding at the very end of a day
  return out;
}

double JulianDay(const UtcDateTime& t) {
  return JulianDayAt0h(t.year, t.month, t.day) + t.MinutesOfDay() / 1440.0;
}

double AtmosphericRefractionDeg(double e) {
  // NOAA spreadsheet, column AE: arc seconds, by elevation band.
  double arcsec = 0;
  if (e > 85.0) {
    arcsec = 0;
  } else if (e > 5.0) {
    const double t = std::tan(Rad(e));
    arcsec = 58.1 / t - 0.07 / (t * t * t) + 0.000086 / std::pow(t, 5);
  } else if (e > -0.575) {
    arcsec = 1735.0 + e * (-518.2 + e * (103.4 + e * (-12.79 + e * 0.711)));
  } else {
    arcsec = -20.772 / std::tan(Rad(e));
  }
  return arcsec / 3600.0;
}

SolarPosition ComputeSolarPosition(const UtcDateTime& t, double lat_deg, double lon_deg) {
  OFFSITE_REQUIRE(std::isfinite(lat_deg) && std::abs(lat_deg) <= 90.0,
                  "solar position: latitude {} deg is not in [-90, 90]", lat_deg);
  OFFSITE_REQUIRE(std::isfinite(lon_deg) && std::abs(lon_deg) <= 180.0,
                  "solar position: longitude {} deg is not in [-180, 180]", lon_deg);
  SolarPosition s;
  s.julian_day = JulianDay(t);
  const double jc = (s.julian_day - 2451545.0) / 36525.0;
  s.julian_century = jc;

  const double l0 = WrapDeg360(280.46646 + jc * (36000.76983 + jc * 0.0003032));  // mean long.
  const double m = 357.52911 + jc * (35999.05029 - 0.0001537 * jc);              // mean anomaly
  const double ecc = 0.016708634 - jc * (0.000042037 + 0.0000001267 * jc);
  const double c = std::sin(Rad(m)) * (1.914602 - jc * (0.004817 + 0.000014 * jc)) +
                   std::sin(Rad(2 * m)) * (0.019993 - 0.000101 * jc) +
                   std::sin(Rad(3 * m)) * 0.000289;  // equation of centre
  const double true_long = l0 + c;
  const double true_anom = m + c;
  s.earth_sun_distance_au =
      (1.000001018 * (1 - ecc * ecc)) / (1 + ecc * std::cos(Rad(true_anom)));
  const double omega = 125.04 - 1934.136 * jc;
  const double app_long = true_long - 0.00569 - 0.00478 * std::sin(Rad(omega));
  const double mean_obliq =
      23.0 + (26.0 + (21.448 - jc * (46.815 + jc * (0.00059 - jc * 0.001813))) / 60.0) / 60.0;
  const double obliq = mean_obliq + 0.00256 * std::cos(Rad(omega));
  s.right_ascension_deg = WrapDeg360(Deg(std::atan2(std::cos(Rad(obliq)) * std::sin(Rad(app_long)),
                                                    std::cos(Rad(app_long)))));
  s.declination_deg = Deg(std::asin(std::sin(Rad(obliq)) * std::sin(Rad(app_long))));

  const double y = std::pow(std::tan(Rad(obliq / 2.0)), 2);
  s.equation_of_time_min =
      4.0 * Deg(y * std::sin(2 * Rad(l0)) - 2 * ecc * std::sin(Rad(m)) +
                4 * ecc * y * std::sin(Rad(m)) * std::cos(2 * Rad(l0)) -
                0.5 * y * y * std::sin(4 * Rad(l0)) - 1.25 * ecc * ecc * std::sin(2 * Rad(m)));

  const double true_solar_min =
      std::fmod(std::fmod(t.MinutesOfDay() + s.equation_of_time_min + 4.0 * lon_deg, 1440.0) +
                    1440.0,
                1440.0);
  s.hour_angle_deg = true_solar_min / 4.0 - 180.0;
  if (s.hour_angle_deg <= -180.0) s.hour_angle_deg += 360.0;

  const double phi = Rad(lat_deg), dec = Rad(s.declination_deg), ha = Rad(s.hour_angle_deg);
  const double cos_zen = std::clamp(
      std::sin(phi) * std::sin(dec) + std::cos(phi) * std::cos(dec) * std::cos(ha), -1.0, 1.0);
  const double zenith_geo = Deg(std::acos(cos_zen));
  s.geometric_elevation_deg = 90.0 - zenith_geo;
  s.refraction_deg = AtmosphericRefractionDeg(s.geometric_elevation_deg);
  s.elevation_deg = s.geometric_elevation_deg + s.refraction_deg;
  s.zenith_deg = 90.0 - s.elevation_deg;
  // Azimuth clockwise from north: atan2 form of NOAA's arccos expression (well defined at
  // the meridian and the poles' neighbourhood).
  s.azimuth_deg = WrapDeg360(
      Deg(std::atan2(std::sin(ha), std::cos(ha) * std::sin(phi) - std::tan(dec) * std::cos(phi))) +
      180.0);
  return s;
}

bool SunSearchOptions::Check() const {
  return std::isfinite(step_min) && step_min > 0 && step_min <= 60 &&
         std::isfinite(min_elevation_deg) && min_elevation_deg > -5 && min_elevation_deg < 90 &&
         std::isfinite(tolerance_deg) && tolerance_deg > 0 &&
         std::isfinite(preferred_local_solar_time_h) && preferred_local_solar_time_h >= 0 &&
         preferred_local_solar_time_h <= 24;
}

SunSearchOptions SunSearchOptions::FromJson(const Json& j, const std::string& context,
                                            const SunSearchOptions& defaults) {
  return ReadCheckedFields(j, context, defaults, "invalid sun search options");
}

Json SunSearchOptions::ToJson() const { return WriteFields(*this); }

SunSearchResult SolveSunForShadowAzimuth(const UtcDateTime& date, double lat_deg, double lon_deg,
                                         double shadow_azimuth_deg,
                                         const SunSearchOptions& options) {
  OFFSITE_REQUIRE(options.Check(), "sun search: invalid options");
  OFFSITE_REQUIRE(std::isfinite(shadow_azimuth_deg), "sun search: shadow azimuth is not finite");
  SunSearchResult result;
  result.shadow_azimuth_deg = WrapDeg360(shadow_azimuth_deg);
  result.sun_azimuth_deg = WrapDeg360(shadow_azimuth_deg + 180.0);
  const double target = result.sun_azimuth_deg;

  UtcDateTime day0 = date;
  day0.hour = day0.minute = 0;
  day0.second = 0;
  // The local solar day: 24 h centred on mean solar noon (12:00 - 4 min per degree east).
  const double start_min = 720.0 - 4.0 * lon_deg - 720.0;
  const int n = static_cast<int>(std::ceil(1440.0 / options.step_min));
  const double step = 1440.0 / n;

  auto sun_at = [&](double minutes) {
    return ComputeSolarPosition(AddMinutes(day0, minutes), lat_deg, lon_deg);
  };
  auto diff_at = [&](const SolarPosition& s) { return WrapDeg180(s.azimuth_deg - target); };

  std::vector<double> minutes(n + 1);
  std::vector<SolarPosition> sun(n + 1);
  double az_rise = 0, az_set = 0, az_high = 0;  // azimuths at the first / last sample up, highest
  result.max_elevation_deg = -90;
  for (int i = 0; i <= n; ++i) {
    minutes[i] = start_min + i * step;
    sun[i] = sun_at(minutes[i]);
    if (sun[i].elevation_deg > result.max_elevation_deg) {
      result.max_elevation_deg = sun[i].elevation_deg;
      az_high = sun[i].azimuth_deg;
    }
    if (sun[i].elevation_deg > options.min_elevation_deg) {
      if (result.samples_up == 0) az_rise = sun[i].azimuth_deg;
      az_set = sun[i].azimuth_deg;
      ++result.samples_up;
    }
  }
  const std::string where = fmt::format("{:04d}-{:02d}-{:02d} at lat {:.4f}, lon {:.4f}",
                                        date.year, date.month, date.day, lat_deg, lon_deg);
  OFFSITE_REQUIRE(result.samples_up > 0,
                  "the sun does not rise above {:.1f} deg on {} (highest elevation {:.2f} deg): "
                  "no shadows to measure",
                  options.min_elevation_deg, where, result.max_elevation_deg);

  for (int i = 0; i < n; ++i) {
    const bool up_a = sun[i].elevation_deg > options.min_elevation_deg;
    const bool up_b = sun[i + 1].elevation_deg > options.min_elevation_deg;
    if (!up_a && !up_b) continue;
    double a = minutes[i], b = minutes[i + 1];
    double fa = diff_at(sun[i]), fb = diff_at(sun[i + 1]);
    // A sign change of the wrapped difference near zero (not the +-180 seam).
    const bool crosses = (fa == 0) || (fa < 0) != (fb < 0);
    if (!crosses || std::abs(fa - fb) > 180.0) continue;
    for (int it = 0; it < 60 && b - a > 1e-6; ++it) {
      const double mid = 0.5 * (a + b);
      const double fm = diff_at(sun_at(mid));
      if (std::abs(fm) < options.tolerance_deg) {
        a = b = mid;
        break;
      }
      if ((fm < 0) == (fa < 0)) {
        a = mid;
        fa = fm;
      } else {
        b = mid;
      }
    }
    const double t_min = 0.5 * (a + b);
    SunSolution sol;
    sol.time = AddMinutes(day0, t_min);
    sol.sun = sun_at(t_min);
    if (sol.sun.elevation_deg <= options.min_elevation_deg) continue;  // crossed while down
    sol.local_mean_solar_time_h = std::fmod(std::fmod(t_min / 60.0 + lon_deg / 15.0, 24.0) + 24.0, 24.0);
    // Skip a duplicate from a root exactly on a sample.
    if (!result.solutions.empty() &&
        std::abs(JulianDay(result.solutions.back().time) - JulianDay(sol.time)) * 1440.0 < 1e-3)
      continue;
    result.solutions.push_back(sol);
  }
  if (result.solutions.empty()) {
    throw Error(fmt::format(
        "the sun never reaches azimuth {:.2f} deg (shadows pointing to {:.2f} deg) while it is "
        "above {:.1f} deg on {}: while up it moves from azimuth {:.1f} deg through {:.1f} deg "
        "(highest, {:.2f} deg elevation) to {:.1f} deg (clockwise from north); check the date, "
        "the place, or the shadow direction (it points away from the sun)",
        target, result.shadow_azimuth_deg, options.min_elevation_deg, where, az_rise, az_high,
        result.max_elevation_deg, az_set));
  }
  const auto pref = [&](const SunSolution& s) {
    const double d = std::abs(s.local_mean_solar_time_h - options.preferred_local_solar_time_h);
    return std::min(d, 24.0 - d);
  };
  result.chosen = *std::min_element(
      result.solutions.begin(), result.solutions.end(),
      [&](const SunSolution& x, const SunSolution& y) { return pref(x) < pref(y); });
  return result;
}

}  // namespace offsite
