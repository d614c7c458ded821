#include "evaluate/reconstruction_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/PolygonMesh.h>
#include <pcl/console/print.h>
#include <pcl/io/obj_io.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace offsite {
namespace {

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext.empty() ? ext : ext.substr(1);
}

double ReadField(const uint8_t* p, uint8_t datatype) {
  switch (datatype) {
    case pcl::PCLPointField::INT8: { int8_t v; std::memcpy(&v, p, 1); return v; }
    case pcl::PCLPointField::UINT8: return *p;
    case pcl::PCLPointField::INT16: { int16_t v; std::memcpy(&v, p, 2); return v; }
    case pcl::PCLPointField::UINT16: { uint16_t v; std::memcpy(&v, p, 2); return v; }
    case pcl::PCLPointField::INT32: { int32_t v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::UINT32: { uint32_t v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::FLOAT32: { float v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::FLOAT64: { double v; std::memcpy(&v, p, 8); return v; }
    default: return std::numeric_limits<double>::quiet_NaN();
  }
}

// Copies x, y, z out of a PCL blob in its stored precision.
void PointsFromBlob(const std::string& path, const pcl::PCLPointCloud2& blob, bool drop_nan,
                    Reconstruction* out) {
  const pcl::PCLPointField* f[3] = {nullptr, nullptr, nullptr};
  const char* names[3] = {"x", "y", "z"};
  for (const auto& field : blob.fields)
    for (int k = 0; k < 3; ++k)
      if (field.name == names[k]) f[k] = &field;
  for (int k = 0; k < 3; ++k)
    if (!f[k]) ThrowFileError(path, fmt::format("no '{}' coordinate field", names[k]));
  const size_t n = static_cast<size_t>(blob.width) * blob.height;
  if (blob.data.size() < n * blob.point_step)
    ThrowFileError(path, "point data is shorter than the header says (truncated file?)");
  out->points.clear();
  out->points.reserve(n);
  size_t first_bad = n;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* row = blob.data.data() + i * blob.point_step;
    Eigen::Vector3d p(ReadField(row + f[0]->offset, f[0]->datatype),
                      ReadField(row + f[1]->offset, f[1]->datatype),
                      ReadField(row + f[2]->offset, f[2]->datatype));
    if (!p.allFinite()) {
      if (!drop_nan) {
        first_bad = std::min(first_bad, i);
        continue;
      }
      ++out->non_finite_dropped;
      continue;
    }
    out->points.push_back(p);
  }
  if (first_bad < n)
    ThrowFileError(path, fmt::format("point {} has a non-finite coordinate (or an unreadable "
                                     "number)", first_bad));
}

void TrianglesFromPolygons(const std::string& path, const std::vector<pcl::Vertices>& polygons,
                           size_t num_vertices, Reconstruction* out) {
  out->triangles.reserve(polygons.size());
  for (size_t i = 0; i < polygons.size(); ++i) {
    const auto& v = polygons[i].vertices;
    if (v.size() < 3)
      ThrowFileError(path, fmt::format("face {} has {} vertices (need at least 3)", i, v.size()));
    for (const auto idx : v)
      if (static_cast<size_t>(idx) >= num_vertices)
        ThrowFileError(path, fmt::format("face {} refers to vertex {} of {}", i, idx, num_vertices));
    if (v.size() > 3) ++out->polygons_fanned;
    for (size_t k = 1; k + 1 < v.size(); ++k)
      out->triangles.emplace_back(static_cast<int>(v[0]), static_cast<int>(v[k]),
                                  static_cast<int>(v[k + 1]));
  }
}

// One point per line: at least three numbers; spaces, tabs or commas between them.
void ReadXyz(const std::string& path, Reconstruction* out) {
  const std::string text = ReadFileToString(path);
  const char* p = text.data();
  const char* const end = p + text.size();
  size_t line_no = 0;
  while (p < end) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', end - p));
    if (!eol) eol = end;
    ++line_no;
    const char* q = p;
    double xyz[3];
    int count = 0;
    bool bad = false;
    while (q < eol) {
      while (q < eol && (*q == ' ' || *q == '\t' || *q == ',' || *q == '\r')) ++q;
      if (q == eol || *q == '#') break;
      double v = 0;
      const char* start = q + (*q == '+' ? 1 : 0);
      const auto r = std::from_chars(start, eol, v);
      if (r.ec != std::errc() ||
          (r.ptr < eol && *r.ptr != ' ' && *r.ptr != '\t' && *r.ptr != ',' && *r.ptr != '\r')) {
        bad = true;
        break;
      }
      if (count < 3) xyz[count] = v;
      ++count;
      q = r.ptr;
    }
    if (bad || (count > 0 && count < 3))
      ThrowFileError(path, fmt::format("line {}: expected at least 3 numbers (x y z ...)", line_no));
    if (count >= 3) {
      const Eigen::Vector3d pt(xyz[0], xyz[1], xyz[2]);
      if (!pt.allFinite()) ThrowFileError(path, fmt::format("line {}: non-finite coordinate", line_no));
      out->points.push_back(pt);
    }
    p = eol + 1;
  }
}

// PCL's PCD reader crashes on some malformed headers, so offsite checks the header and
// the data size first: keywords, matching field lists, WIDTH * HEIGHT = POINTS, and for
// binary data enough bytes.
void CheckPcdHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowFileError(path, "cannot be read");
  std::string line;
  std::vector<std::string> fields, sizes, types, counts;
  long long width = -1, height = -1, points = -1;
  std::string data;
  auto tokens = [](const std::string& l) {
    std::vector<std::string> t;
    std::istringstream ss(l);
    for (std::string w; ss >> w;) t.push_back(w);
    return t;
  };
  auto integer = [&](const std::vector<std::string>& t, const char* key) {
    long long v = -1;
    if (t.size() != 2 || std::from_chars(t[1].data(), t[1].data() + t[1].size(), v).ec != std::errc() ||
        v < 0)
      ThrowFileError(path, fmt::format("not a PCD file: bad {} line", key));
    return v;
  };
  int lines = 0;
  while (data.empty() && std::getline(in, line)) {
    if (++lines > 64) break;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> t = tokens(line);
    const std::string& key = t[0];
    const std::vector<std::string> rest(t.begin() + 1, t.end());
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    else if (key == "FIELDS") fields = rest;
    else if (key == "SIZE") sizes = rest;
    else if (key == "TYPE") types = rest;
    else if (key == "COUNT") counts = rest;
    else if (key == "WIDTH") width = integer(t, "WIDTH");
    else if (key == "HEIGHT") height = integer(t, "HEIGHT");
    else if (key == "POINTS") points = integer(t, "POINTS");
    else if (key == "DATA" && t.size() == 2) data = t[1];
    else ThrowFileError(path, fmt::format("not a PCD file: unexpected header line \"{}\"", line));
  }
  if (data.empty() || fields.empty() || width < 0 || height < 0)
    ThrowFileError(path, "not a PCD file: incomplete header (FIELDS, WIDTH, HEIGHT, DATA needed)");
  if (sizes.size() != fields.size() || types.size() != fields.size() ||
      (!counts.empty() && counts.size() != fields.size()))
    ThrowFileError(path, "PCD header: FIELDS, SIZE, TYPE and COUNT differ in length");
  if (points >= 0 && points != width * height)
    ThrowFileError(path, "PCD header: POINTS is not WIDTH * HEIGHT");
  if (data != "ascii" && data != "binary" && data != "binary_compressed")
    ThrowFileError(path, fmt::format("PCD header: unknown DATA \"{}\"", data));
  long long point_size = 0;
  for (size_t i = 0; i < fields.size(); ++i) {
    long long size = 0, count = 1;
    std::from_chars(sizes[i].data(), sizes[i].data() + sizes[i].size(), size);
    if (!counts.empty()) std::from_chars(counts[i].data(), counts[i].data() + counts[i].size(), count);
    if (size != 1 && size != 2 && size != 4 && size != 8)
      ThrowFileError(path, fmt::format("PCD header: bad SIZE \"{}\"", sizes[i]));
    if (types[i] != "F" && types[i] != "I" && types[i] != "U")
      ThrowFileError(path, fmt::format("PCD header: bad TYPE \"{}\"", types[i]));
    if (count < 1) ThrowFileError(path, "PCD header: bad COUNT");
    point_size += size * count;
  }
  const long long start = static_cast<long long>(in.tellg());
  in.seekg(0, std::ios::end);
  const long long remaining = static_cast<long long>(in.tellg()) - start;
  if (data == "binary" && remaining < point_size * width * height)
    ThrowFileError(path, fmt::format("truncated PCD: {} data bytes for {} points of {} bytes",
                                     remaining, width * height, point_size));
  if (data == "binary_compressed") {
    uint32_t sizes_in[2] = {0, 0};
    in.seekg(start);
    if (remaining < 8 || !in.read(reinterpret_cast<char*>(sizes_in), 8) ||
        static_cast<long long>(sizes_in[0]) > remaining - 8 ||
        static_cast<long long>(sizes_in[1]) != point_size * width * height)
      ThrowFileError(path, "truncated or inconsistent compressed PCD data");
  }
}

}  // namespace

Reconstruction ReadReconstruction(const std::string& path) {
  namespace fs = std::filesystem;
  if (!fs::exists(path)) ThrowFileError(path, "no such file");
  if (!fs::is_regular_file(path)) ThrowFileError(path, "not a regular file");
  if (fs::file_size(path) == 0) ThrowFileError(path, "empty file");
  Reconstruction rec;
  rec.path = path;
  rec.format = LowerExtension(path);
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);
  if (rec.format == "ply" || rec.format == "obj") {
    pcl::PolygonMesh mesh;
    const int rc = rec.format == "ply" ? pcl::io::loadPLYFile(path, mesh)
                                       : pcl::io::loadOBJFile(path, mesh);
    if (rc < 0) ThrowFileError(path, fmt::format("PCL cannot read this {} file (corrupt or truncated?)",
                                                 rec.format == "ply" ? "PLY" : "OBJ"));
    PointsFromBlob(path, mesh.cloud, /*drop_nan=*/false, &rec);
    TrianglesFromPolygons(path, mesh.polygons, rec.points.size(), &rec);
  } else if (rec.format == "pcd") {
    CheckPcdHeader(path);
    pcl::PCLPointCloud2 blob;
    if (pcl::io::loadPCDFile(path, blob) < 0)
      ThrowFileError(path, "PCL cannot read this PCD file (corrupt or truncated?)");
    PointsFromBlob(path, blob, /*drop_nan=*/true, &rec);
  } else if (rec.format == "xyz") {
    ReadXyz(path, &rec);
  } else {
    ThrowFileError(path, "unknown reconstruction format (expected .ply, .pcd, .obj or .xyz)");
  }
  if (rec.points.empty())
    ThrowFileError(path, rec.non_finite_dropped
                             ? fmt::format("no finite points ({} not-a-number points)",
                                           rec.non_finite_dropped)
                             : std::string("no points"));
  return rec;
}

}  // namespace offsite
