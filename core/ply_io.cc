#include "core/ply_io.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace offsite {
namespace {

template <typename T>
void Put(std::ostream& out, T v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

enum class PlyType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

bool ParseType(const std::string& s, PlyType* t) {
  static const std::map<std::string, PlyType> kTypes = {
      {"char", PlyType::kInt8},     {"int8", PlyType::kInt8},     {"uchar", PlyType::kUInt8},
      {"uint8", PlyType::kUInt8},   {"short", PlyType::kInt16},   {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUInt16}, {"uint16", PlyType::kUInt16}, {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},   {"uint", PlyType::kUInt32},   {"uint32", PlyType::kUInt32},
      {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  auto it = kTypes.find(s);
  if (it == kTypes.end()) return false;
  *t = it->second;
  return true;
}

size_t TypeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8: case PlyType::kUInt8: return 1;
    case PlyType::kInt16: case PlyType::kUInt16: return 2;
    case PlyType::kInt32: case PlyType::kUInt32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUInt8;
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> props;
};

enum class Format { kAscii, kBinaryLE, kBinaryBE };

class Reader {
 public:
  Reader(const std::string& path, std::istream& in, Format f) : path_(path), in_(in), f_(f) {}

  double Read(PlyType t) {
    if (f_ == Format::kAscii) {
      std::string tok;
      if (!(in_ >> tok)) Fail();
      try {
        return std::stod(tok);
      } catch (...) {
        ThrowFileError(path_, "bad number '" + tok + "' in ascii data");
      }
    }
    unsigned char buf[8];
    const size_t n = TypeSize(t);
    if (!in_.read(reinterpret_cast<char*>(buf), n)) Fail();
    if (f_ == Format::kBinaryBE) std::reverse(buf, buf + n);
    switch (t) {
      case PlyType::kInt8: { int8_t v; std::memcpy(&v, buf, 1); return v; }
      case PlyType::kUInt8: return buf[0];
      case PlyType::kInt16: { int16_t v; std::memcpy(&v, buf, 2); return v; }
      case PlyType::kUInt16: { uint16_t v; std::memcpy(&v, buf, 2); return v; }
      case PlyType::kInt32: { int32_t v; std::memcpy(&v, buf, 4); return v; }
      case PlyType::kUInt32: { uint32_t v; std::memcpy(&v, buf, 4); return v; }
      case PlyType::kFloat32: { float v; std::memcpy(&v, buf, 4); return v; }
      case PlyType::kFloat64: { double v; std::memcpy(&v, buf, 8); return v; }
    }
    return 0;
  }

  // A list's item count: a whole number from 0 to kMaxListCount (no face has more
  // corners), else an error naming the file.
  size_t ReadCount(PlyType t) {
    const double v = Read(t);
    if (!(v >= 0 && v <= kMaxListCount && v == std::floor(v)))
      ThrowFileError(path_, fmt::format("bad list count {} in the data", v));
    return static_cast<size_t>(v);
  }

  // A value stored in an int (vertex index, label, building id): a whole number in int's
  // range, else an error naming the file and `what`.
  int ReadInt(PlyType t, const char* what) {
    const double v = Read(t);
    if (!(v >= std::numeric_limits<int>::min() && v <= std::numeric_limits<int>::max() &&
          v == std::floor(v)))
      ThrowFileError(path_, fmt::format("bad {} {} in the data", what, v));
    return static_cast<int>(v);
  }

  // Reads past one value of `p` (a list: its count and its items).
  void Skip(const Property& p) {
    if (!p.is_list) {
      Read(p.type);
      return;
    }
    const size_t n = ReadCount(p.count_type);
    for (size_t j = 0; j < n; ++j) Read(p.type);
  }

  static constexpr double kMaxListCount = 1 << 20;

 private:
  [[noreturn]] void Fail() { ThrowFileError(path_, "truncated PLY: data ends before the header's counts"); }
  const std::string& path_;
  std::istream& in_;
  Format f_;
};

}  // namespace

void WritePointCloudPly(const std::string& path, const PointCloud& c, bool dbl) {
  const bool has_n = !c.normals.empty(), has_c = !c.colors.empty();
  OFFSITE_CHECK(!has_n || c.normals.size() == c.size(), "normals size mismatch in {}", path);
  OFFSITE_CHECK(!has_c || c.colors.size() == c.size(), "colors size mismatch in {}", path);
  for (const auto& [name, v] : c.scalars)
    OFFSITE_CHECK(v.size() == c.size(), "scalar {} size mismatch in {}", name, path);
  WriteFileAtomically(
      path,
      [&](std::ostream& out) {
        out << "ply\nformat binary_little_endian 1.0\ncomment offsite\n";
        out << "element vertex " << c.size() << "\n";
        const char* t = dbl ? "double" : "float";
        out << "property " << t << " x\nproperty " << t << " y\nproperty " << t << " z\n";
        if (has_n) out << "property float nx\nproperty float ny\nproperty float nz\n";
        if (has_c) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
        for (const auto& kv : c.scalars) out << "property float " << kv.first << "\n";
        out << "end_header\n";
        for (size_t i = 0; i < c.size(); ++i) {
          for (int k = 0; k < 3; ++k) {
            if (dbl) Put<double>(out, c.points[i][k]);
            else Put<float>(out, static_cast<float>(c.points[i][k]));
          }
          if (has_n)
            for (int k = 0; k < 3; ++k) Put<float>(out, c.normals[i][k]);
          if (has_c)
            for (int k = 0; k < 3; ++k) Put<uint8_t>(out, c.colors[i][k]);
          for (const auto& kv : c.scalars) Put<float>(out, kv.second[i]);
        }
      },
      true);
}

void WriteMeshPly(const std::string& path, const TriangleMesh& m) {
  const bool has_n = m.vertex_normals.size() == m.vertices.size() && !m.vertices.empty();
  const bool has_c = m.vertex_colors.size() == m.vertices.size() && !m.vertices.empty();
  const bool has_l = m.triangle_labels.size() == m.triangles.size() && !m.triangles.empty();
  const bool has_b = m.triangle_building_ids.size() == m.triangles.size() && !m.triangles.empty();
  WriteFileAtomically(
      path,
      [&](std::ostream& out) {
        out << "ply\nformat binary_little_endian 1.0\ncomment offsite\n";
        out << "element vertex " << m.vertices.size() << "\n";
        out << "property float x\nproperty float y\nproperty float z\n";
        if (has_n) out << "property float nx\nproperty float ny\nproperty float nz\n";
        if (has_c) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
        out << "element face " << m.triangles.size() << "\n";
        out << "property list uchar int vertex_indices\n";
        if (has_l) out << "property uchar label\n";
        if (has_b) out << "property int building\n";
        out << "end_header\n";
        for (size_t i = 0; i < m.vertices.size(); ++i) {
          for (int k = 0; k < 3; ++k) Put<float>(out, m.vertices[i][k]);
          if (has_n)
            for (int k = 0; k < 3; ++k) Put<float>(out, m.vertex_normals[i][k]);
          if (has_c)
            for (int k = 0; k < 3; ++k)
              Put<uint8_t>(out, static_cast<uint8_t>(
                                    std::lround(std::clamp(m.vertex_colors[i][k], 0.f, 1.f) * 255)));
        }
        for (size_t t = 0; t < m.triangles.size(); ++t) {
          Put<uint8_t>(out, 3);
          for (int k = 0; k < 3; ++k) Put<int32_t>(out, m.triangles[t][k]);
          if (has_l) Put<uint8_t>(out, static_cast<uint8_t>(m.triangle_labels[t]));
          if (has_b) Put<int32_t>(out, m.triangle_building_ids[t]);
        }
      },
      true);
}

namespace {

struct PlyHeader {
  Format format = Format::kAscii;
  std::vector<Element> elements;
};

// A header line or token as it may be quoted in a message: at most 60 characters, bytes
// outside printable ASCII as \xNN (a binary file must not write raw bytes to the terminal).
std::string Quoted(const std::string& text) {
  std::string out = "'";
  for (size_t i = 0; i < text.size() && i < 60; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    out += c >= 0x20 && c < 0x7f ? std::string(1, static_cast<char>(c)) : fmt::format("\\x{:02x}", c);
  }
  return out + (text.size() > 60 ? "...'" : "'");
}

// Stage 1: the header, from the "ply" magic to end_header; `in` is left at the data.
PlyHeader ReadPlyHeader(const std::string& path, std::istream& in) {
  std::string line;
  if (!std::getline(in, line)) ThrowFileError(path, "empty file");
  if (line.rfind("ply", 0) != 0) ThrowFileError(path, "not a PLY file (no 'ply' magic)");
  PlyHeader header;
  std::vector<Element>& elements = header.elements;
  bool have_format = false, ended = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw == "format") {
      std::string f;
      ls >> f;
      if (f == "ascii") header.format = Format::kAscii;
      else if (f == "binary_little_endian") header.format = Format::kBinaryLE;
      else if (f == "binary_big_endian") header.format = Format::kBinaryBE;
      else ThrowFileError(path, "unknown PLY format " + Quoted(f));
      have_format = true;
    } else if (kw == "element") {
      Element e;
      long long count = -1;
      ls >> e.name >> count;
      if (count < 0) ThrowFileError(path, "bad element line " + Quoted(line));
      e.count = static_cast<size_t>(count);
      elements.push_back(e);
    } else if (kw == "property") {
      if (elements.empty()) ThrowFileError(path, "property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
        if (!ParseType(ct, &p.count_type) || !ParseType(it, &p.type))
          ThrowFileError(path, "bad list property " + Quoted(line));
      } else {
        ls >> p.name;
        if (!ParseType(t, &p.type)) ThrowFileError(path, "unknown property type " + Quoted(t));
      }
      elements.back().props.push_back(p);
    } else if (kw == "end_header") {
      ended = true;
      break;
    } else if (kw == "comment" || kw == "obj_info" || kw.empty()) {
      continue;
    } else {
      ThrowFileError(path, "unexpected header line " + Quoted(line));
    }
  }
  if (!ended || !have_format) ThrowFileError(path, "PLY header is incomplete (no end_header)");
  return header;
}

// Where a vertex element keeps its coordinates, normals and colours (-1: not there).
struct VertexColumns {
  int x = -1, y = -1, z = -1, nx = -1, ny = -1, nz = -1, r = -1, g = -1, b = -1;
  bool has_n = false, has_c = false;
  double color_scale = 1;  // float colours are in [0, 1]
};

VertexColumns FindVertexColumns(const Element& e, const std::string& path) {
  VertexColumns v;
  for (size_t k = 0; k < e.props.size(); ++k) {
    const std::string& n = e.props[k].name;
    if (n == "x") v.x = k; else if (n == "y") v.y = k; else if (n == "z") v.z = k;
    else if (n == "nx") v.nx = k; else if (n == "ny") v.ny = k; else if (n == "nz") v.nz = k;
    else if (n == "red" || n == "r") v.r = k; else if (n == "green" || n == "g") v.g = k;
    else if (n == "blue" || n == "b") v.b = k;
  }
  if (v.x < 0 || v.y < 0 || v.z < 0) ThrowFileError(path, "vertex element has no x, y, z");
  v.has_n = v.nx >= 0 && v.ny >= 0 && v.nz >= 0;
  v.has_c = v.r >= 0 && v.g >= 0 && v.b >= 0;
  if (v.has_c)
    v.color_scale = e.props[v.r].type == PlyType::kFloat32 ||
                            e.props[v.r].type == PlyType::kFloat64
                        ? 255.0
                        : 1.0;
  return v;
}

// Stage 2: the vertex element into `c`: points, normals and colours where it has them,
// every other scalar property into `scalars` under its name (lists are skipped).
void ReadVertices(const Element& e, const std::string& path, Reader* reader, PointCloud* c) {
  const VertexColumns v = FindVertexColumns(e, path);
  c->points.resize(e.count);
  if (v.has_n) c->normals.resize(e.count);
  if (v.has_c) c->colors.resize(e.count);
  std::vector<std::pair<size_t, std::vector<float>*>> extra;
  for (size_t k = 0; k < e.props.size(); ++k) {
    const int ki = static_cast<int>(k);
    if (e.props[k].is_list || ki == v.x || ki == v.y || ki == v.z ||
        (v.has_n && (ki == v.nx || ki == v.ny || ki == v.nz)) ||
        (v.has_c && (ki == v.r || ki == v.g || ki == v.b)))
      continue;
    std::vector<float>& values = c->scalars[e.props[k].name];
    values.resize(e.count);
    extra.emplace_back(k, &values);
  }
  std::vector<double> vals(e.props.size());
  for (size_t i = 0; i < e.count; ++i) {
    for (size_t k = 0; k < e.props.size(); ++k) {
      const Property& p = e.props[k];
      if (p.is_list) {
        reader->Skip(p);
        vals[k] = 0;
      } else {
        vals[k] = reader->Read(p.type);
      }
    }
    c->points[i] = Eigen::Vector3d(vals[v.x], vals[v.y], vals[v.z]);
    if (!c->points[i].allFinite())
      ThrowFileError(path, fmt::format("vertex {} has a NaN or infinite coordinate", i));
    if (v.has_n) c->normals[i] = Eigen::Vector3f(vals[v.nx], vals[v.ny], vals[v.nz]);
    for (const auto& [k, values] : extra) (*values)[i] = static_cast<float>(vals[k]);
    if (v.has_c) {
      const int rgb[3] = {v.r, v.g, v.b};
      for (int k = 0; k < 3; ++k)
        c->colors[i][k] =
            static_cast<uint8_t>(std::clamp(vals[rgb[k]] * v.color_scale, 0.0, 255.0));
    }
  }
}

// Stage 3: the face element: polygons fanned into triangles, with their "label" and
// "building" properties (as WriteMeshPly writes them) where it has them.
void ReadFaces(const Element& e, Reader* reader, PlyData* out) {
  int il = -1, ib = -1;
  for (size_t k = 0; k < e.props.size(); ++k) {
    if (e.props[k].name == "label") il = k;
    if (e.props[k].name == "building") ib = k;
  }
  for (size_t i = 0; i < e.count; ++i) {
    std::vector<int> idx;
    int label = 0, building = -1;
    for (size_t k = 0; k < e.props.size(); ++k) {
      const Property& p = e.props[k];
      if (p.is_list) {
        const bool indices = p.name == "vertex_indices" || p.name == "vertex_index";
        if (!indices) {
          reader->Skip(p);
          continue;
        }
        const size_t n = reader->ReadCount(p.count_type);
        idx.resize(n);
        for (size_t j = 0; j < n; ++j) idx[j] = reader->ReadInt(p.type, "vertex index");
      } else if (static_cast<int>(k) == il) {
        label = reader->ReadInt(p.type, "face label");
      } else if (static_cast<int>(k) == ib) {
        building = reader->ReadInt(p.type, "building id");
      } else {
        reader->Read(p.type);
      }
    }
    for (size_t j = 1; j + 1 < idx.size(); ++j) {
      out->triangles.emplace_back(idx[0], idx[j], idx[j + 1]);
      if (il >= 0) out->face_labels.push_back(label);
      if (ib >= 0) out->face_building_ids.push_back(building);
    }
  }
}

// Stage 4: every face names a vertex of the file.
void CheckFaceIndices(const PlyData& data, const std::string& path) {
  const int nv = static_cast<int>(data.vertices.size());
  for (size_t t = 0; t < data.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (data.triangles[t][k] < 0 || data.triangles[t][k] >= nv)
        ThrowFileError(path, fmt::format("face {} refers to vertex {} of {}", t,
                                         data.triangles[t][k], nv));
}

}  // namespace

PlyData ReadPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowFileError(path, FileExists(path) ? "cannot be read" : "no such file");
  const PlyHeader header = ReadPlyHeader(path, in);
  // The counts must fit the file: each item takes at least its fixed-size properties (and
  // a list's count) in binary, or two characters in ASCII. A wrong count is an error naming
  // the file, not an allocation of whatever it says.
  const std::streampos data_start = in.tellg();
  in.seekg(0, std::ios::end);
  const double data_bytes = static_cast<double>(in.tellg() - data_start);
  in.seekg(data_start);
  double need = 0;
  for (const Element& e : header.elements) {
    double item = 0;
    for (const Property& p : e.props)
      item += header.format == Format::kAscii ? 2 : TypeSize(p.is_list ? p.count_type : p.type);
    need += static_cast<double>(e.count) * std::max(item, header.format == Format::kAscii ? 1.0 : 0.0);
    if (need > data_bytes)
      ThrowFileError(path, fmt::format("element {} of {} items needs at least {:.0f} bytes, the "
                                       "file has {:.0f} after its header (a wrong count, or a "
                                       "truncated file)",
                                       Quoted(e.name), e.count, need, data_bytes));
  }
  PlyData out;
  Reader reader(path, in, header.format);
  for (const Element& e : header.elements) {
    if (e.name == "vertex") {
      ReadVertices(e, path, &reader, &out.vertices);
    } else if (e.name == "face") {
      ReadFaces(e, &reader, &out);
    } else {  // skipped
      for (size_t i = 0; i < e.count; ++i)
        for (const Property& p : e.props) reader.Skip(p);
    }
  }
  CheckFaceIndices(out, path);
  return out;
}

}  // namespace offsite
