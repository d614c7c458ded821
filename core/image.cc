#include "core/image.h"

#include <fcntl.h>
#include <sys/uio.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace offsite {

void WriteImage(const std::string& path, const ImageRgb8& image) {
  OFFSITE_CHECK(image.width > 0 && image.height > 0, "empty image for {}", path);
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  AtomicFile file(path);
  bool ok = false;
  try {
    ok = cv::imwrite(file.temp_path(), bgr);
  } catch (const cv::Exception& e) {
    ThrowFileError(path, std::string("cannot encode image: ") + e.what());
  }
  if (!ok) ThrowFileError(path, "cannot write image (unknown extension or disk full)");
  file.Commit();
}

ImageRgb8 ReadImageRgb8(const std::string& path) {
  if (!FileExists(path)) ThrowFileError(path, "no such file");
  cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  if (bgr.empty()) ThrowFileError(path, "not a readable image");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  ImageRgb8 out(rgb.cols, rgb.rows);
  for (int y = 0; y < rgb.rows; ++y)
    std::memcpy(out.At(0, y), rgb.ptr<uint8_t>(y), static_cast<size_t>(rgb.cols) * 3);
  return out;
}

void WritePfm(const std::string& path, const ImageF32& im) {
  OFFSITE_CHECK(im.channels == 1 || im.channels == 3, "PFM needs 1 or 3 channels");
  // Rows bottom first, handed to the kernel straight from the image in few large writev
  // calls: one write per row (24 KB at 6000 px, not a whole number of pages) costs four
  // times as much as the copy itself.
  AtomicFile file(path);
  const int fd = ::open(file.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) ThrowFileError(path, std::string("cannot open for writing: ") + std::strerror(errno));
  const std::string header = std::string(im.channels == 3 ? "PF" : "Pf") + "\n" +
                             std::to_string(im.width) + " " + std::to_string(im.height) +
                             "\n-1\n";
  const size_t row_bytes = static_cast<size_t>(im.width) * im.channels * sizeof(float);
  std::vector<iovec> iov;
  iov.reserve(static_cast<size_t>(im.height) + 1);
  iov.push_back({const_cast<char*>(header.data()), header.size()});
  for (int y = im.height - 1; y >= 0; --y)
    iov.push_back({const_cast<float*>(&im.data[static_cast<size_t>(y) * im.width * im.channels]),
                   row_bytes});
  size_t k = 0;
  bool ok = true;
  while (k < iov.size() && ok) {
    const int n = static_cast<int>(std::min<size_t>(iov.size() - k, IOV_MAX));
    const ssize_t wrote = ::writev(fd, &iov[k], n);
    if (wrote <= 0) {
      ok = wrote < 0 && errno == EINTR;
      continue;
    }
    // Skip what was written; a short write resumes inside the vector it stopped in.
    size_t left = static_cast<size_t>(wrote);
    while (k < iov.size() && left >= iov[k].iov_len) left -= iov[k++].iov_len;
    if (left > 0) {
      iov[k].iov_base = static_cast<char*>(iov[k].iov_base) + left;
      iov[k].iov_len -= left;
    }
  }
  const int err = ok ? 0 : errno;
  if (::close(fd) != 0 && ok) ThrowFileError(path, std::string("close failed: ") + std::strerror(errno));
  if (!ok) ThrowFileError(path, std::string("write failed: ") + std::strerror(err ? err : ENOSPC));
  file.Commit();
}

namespace {
// Before a map's pixels are allocated: the file holds at least the w x h x c floats its
// header declares (a corrupt header must not allocate gigabytes), else an error naming it.
void RequireDataBytes(const std::string& path, std::ifstream& in, int w, int h, int c) {
  const std::streampos at = in.tellg();
  in.seekg(0, std::ios::end);
  const std::streampos end = in.tellg();
  in.seekg(at);
  const double need = 4.0 * w * h * c;
  const double have = at >= 0 && end >= at ? static_cast<double>(end - at) : 0.0;
  if (need > have)
    ThrowFileError(path, fmt::format("truncated: the header declares {} x {} x {} floats ({:.0f} "
                                     "bytes) but {:.0f} bytes follow it", w, h, c, need, have));
}
}  // namespace

ImageF32 ReadPfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowFileError(path, "no such file");
  std::string magic;
  int w = 0, h = 0;
  double scale = 0;
  in >> magic >> w >> h >> scale;
  in.get();
  if ((magic != "Pf" && magic != "PF") || w <= 0 || h <= 0 || scale == 0)
    ThrowFileError(path, "not a PFM file");
  RequireDataBytes(path, in, w, h, magic == "PF" ? 3 : 1);
  ImageF32 im(w, h, magic == "PF" ? 3 : 1);
  const size_t row = static_cast<size_t>(w) * im.channels;
  for (int y = h - 1; y >= 0; --y)
    if (!in.read(reinterpret_cast<char*>(&im.data[y * row]), row * sizeof(float)))
      ThrowFileError(path, "truncated PFM data");
  if (scale > 0) {  // big-endian data
    for (float& f : im.data) {
      uint32_t u;
      std::memcpy(&u, &f, 4);
      u = __builtin_bswap32(u);
      std::memcpy(&f, &u, 4);
    }
  }
  return im;
}

void WriteColmapArray(const std::string& path, const ImageF32& im) {
  WriteFileAtomically(
      path,
      [&](std::ostream& out) {
        out << im.width << "&" << im.height << "&" << im.channels << "&";
        std::vector<float> col(static_cast<size_t>(im.width) * im.height * im.channels);
        size_t i = 0;
        for (int c = 0; c < im.channels; ++c)
          for (int y = 0; y < im.height; ++y)
            for (int x = 0; x < im.width; ++x) col[i++] = im.At(x, y, c);
        out.write(reinterpret_cast<const char*>(col.data()), col.size() * sizeof(float));
      },
      true);
}

ImageF32 ReadColmapArray(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowFileError(path, "no such file");
  int w = 0, h = 0, c = 0;
  char a = 0, b = 0, d = 0;
  in >> w >> a >> h >> b >> c >> d;
  if (a != '&' || b != '&' || d != '&' || w <= 0 || h <= 0 || c <= 0 || c > 16)
    ThrowFileError(path, "not a COLMAP array file");
  RequireDataBytes(path, in, w, h, c);
  ImageF32 im(w, h, c);
  std::vector<float> col(im.data.size());
  if (!in.read(reinterpret_cast<char*>(col.data()), col.size() * sizeof(float)))
    ThrowFileError(path, "truncated COLMAP array data");
  size_t i = 0;
  for (int ch = 0; ch < c; ++ch)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) im.At(x, y, ch) = col[i++];
  return im;
}

void Colormap(double t, uint8_t rgb[3]) {
  // Piecewise-linear viridis approximation (9 stops).
  static const float kStops[9][3] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},
                                     {44, 113, 142}, {33, 144, 141}, {39, 173, 129},
                                     {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
  if (!std::isfinite(t)) t = 1.0;
  t = std::clamp(t, 0.0, 1.0) * 8.0;
  const int i = std::min(7, static_cast<int>(t));
  const double f = t - i;
  for (int k = 0; k < 3; ++k)
    rgb[k] = static_cast<uint8_t>(std::lround(kStops[i][k] * (1 - f) + kStops[i + 1][k] * f));
}

}  // namespace offsite
