// Mesh files: PLY through core's strict reader/writer (keeps labels, building ids and
// colours, and detects truncation exactly), OBJ written here (vertex colours, one object per building
// and label), everything else through assimp (import: any format it knows; export: glb,
// gltf-embedded, stl).
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <tuple>
#include <unordered_map>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/ply_io.h"
#include "scenes/cityjson_io.h"
#include "scenes/mesh_file_io.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace fs = std::filesystem;

namespace {

std::string LowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// Object names written by WriteMeshFile: "offsite_b<building>_<label>".
std::string GroupName(int building, SurfaceLabel label) {
  return fmt::format("offsite_b{}_{}", building, SurfaceLabelName(label));
}
bool ParseGroupName(const std::string& name, int* building, SurfaceLabel* label) {
  static const std::regex re("offsite_b(-?[0-9]+)_([a-z_]+).*");
  std::smatch m;
  if (!std::regex_match(name, m, re)) return false;
  *building = std::stoi(m[1].str());
  for (int l = 0; l <= static_cast<int>(SurfaceLabel::kVegetation); ++l) {
    if (m[2].str().rfind(SurfaceLabelName(static_cast<SurfaceLabel>(l)), 0) == 0 &&
        std::string(SurfaceLabelName(static_cast<SurfaceLabel>(l))).size() == m[2].str().size()) {
      *label = static_cast<SurfaceLabel>(l);
      return true;
    }
  }
  return false;
}

TriangleMesh MeshFromPly(const std::string& path, std::vector<Eigen::Vector3d>* positions) {
  PlyData ply = ReadPly(path);
  TriangleMesh mesh;
  mesh.vertices.reserve(ply.vertices.size());
  for (const auto& p : ply.vertices.points) mesh.vertices.push_back(p.cast<float>());
  if (positions) *positions = ply.vertices.points;  // full precision (double PLYs)
  if (ply.vertices.colors.size() == ply.vertices.size())
    for (const auto& c : ply.vertices.colors) mesh.vertex_colors.push_back(c.cast<float>() / 255.f);
  if (ply.vertices.normals.size() == ply.vertices.size()) mesh.vertex_normals = ply.vertices.normals;
  mesh.triangles = std::move(ply.triangles);
  if (ply.face_building_ids.size() == mesh.triangles.size())
    mesh.triangle_building_ids = std::move(ply.face_building_ids);
  if (ply.face_labels.size() == mesh.triangles.size()) {
    mesh.triangle_labels.reserve(ply.face_labels.size());
    for (int l : ply.face_labels)
      mesh.triangle_labels.push_back(l >= 0 && l <= static_cast<int>(SurfaceLabel::kVegetation)
                                         ? static_cast<SurfaceLabel>(l)
                                         : SurfaceLabel::kUnknown);
  }
  return mesh;
}

Eigen::Vector3f MaterialColor(const aiMaterial* m) {
  aiColor4D c(0.7f, 0.7f, 0.7f, 1.f);
  if (m->Get(AI_MATKEY_BASE_COLOR, c) != AI_SUCCESS) m->Get(AI_MATKEY_COLOR_DIFFUSE, c);
  return Eigen::Vector3f(c.r, c.g, c.b);
}

std::string MaterialTexture(const aiMaterial* m, const fs::path& dir) {
  aiString tex;
  if (m->GetTexture(aiTextureType_BASE_COLOR, 0, &tex) != AI_SUCCESS &&
      m->GetTexture(aiTextureType_DIFFUSE, 0, &tex) != AI_SUCCESS)
    return "";
  std::string s = tex.C_Str();
  if (s.empty() || s[0] == '*') return "";  // embedded textures are not supported as files
  fs::path p(s);
  if (p.is_relative()) p = dir / p;
  return p.lexically_normal().string();
}

// The object a node's triangles belong to (MeshObjects): its name less a trailing
// "_<number>"; "" for an unnamed node.
std::string ObjectKey(const std::string& name) {
  static const std::regex part("(.+)_[0-9]+");
  std::smatch m;
  return std::regex_match(name, m, part) ? m[1].str() : name;
}

// Walks the node tree applying each node's transform to its meshes; records each
// triangle's object (by ObjectKey) in `objects`.
void CollectNode(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent,
                 TriangleMesh* out, size_t* dropped_primitives, bool* any_colors, bool* any_uvs,
                 bool* any_groups, std::map<std::string, int>* object_of_key, MeshObjects* objects) {
  const aiMatrix4x4 world = parent * node->mTransformation;
  int object = -1;
  if (node->mNumMeshes > 0) {
    std::string key = ObjectKey(node->mName.C_Str());
    if (key.empty()) key = "(unnamed node " + std::to_string(objects->names.size()) + ")";
    auto it = object_of_key->emplace(key, static_cast<int>(objects->names.size())).first;
    if (it->second == static_cast<int>(objects->names.size())) objects->names.push_back(key);
    object = it->second;
  }
  int node_building = -1;
  SurfaceLabel node_label = SurfaceLabel::kUnknown;
  const bool node_group = ParseGroupName(node->mName.C_Str(), &node_building, &node_label);
  for (unsigned mi = 0; mi < node->mNumMeshes; ++mi) {
    const aiMesh* am = scene->mMeshes[node->mMeshes[mi]];
    int building = node_building;
    SurfaceLabel label = node_label;
    const bool group = ParseGroupName(am->mName.C_Str(), &building, &label) || node_group;
    *any_groups = *any_groups || group;
    // Only referenced vertices are kept (glTF files often share one big vertex buffer).
    std::unordered_map<unsigned, int> remap;
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) {
        ++*dropped_primitives;
        continue;
      }
      Eigen::Vector3i tri;
      for (int k = 0; k < 3; ++k) {
        const unsigned vi = face.mIndices[k];
        auto it = remap.find(vi);
        if (it == remap.end()) {
          it = remap.emplace(vi, static_cast<int>(out->vertices.size())).first;
          const aiVector3D p = world * am->mVertices[vi];
          out->vertices.emplace_back(p.x, p.y, p.z);
          if (am->HasVertexColors(0)) {
            const aiColor4D& c = am->mColors[0][vi];
            out->vertex_colors.emplace_back(c.r, c.g, c.b);
          } else {
            out->vertex_colors.emplace_back(-1.f, -1.f, -1.f);  // filled in below
          }
          if (am->HasTextureCoords(0)) {
            const aiVector3D& t = am->mTextureCoords[0][vi];
            out->vertex_uvs.emplace_back(t.x, t.y);
          } else {
            out->vertex_uvs.emplace_back(0.f, 0.f);
          }
          *any_colors = *any_colors || am->HasVertexColors(0);
          *any_uvs = *any_uvs || am->HasTextureCoords(0);
        }
        tri[k] = it->second;
      }
      out->triangles.push_back(tri);
      out->triangle_materials.push_back(static_cast<int32_t>(am->mMaterialIndex));
      out->triangle_labels.push_back(label);
      out->triangle_building_ids.push_back(building);
      objects->triangle_object.push_back(object);
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    CollectNode(scene, node->mChildren[c], world, out, dropped_primitives, any_colors, any_uvs,
                any_groups, object_of_key, objects);
}

TriangleMesh MeshFromAssimp(const std::string& path, MeshObjects* objects) {
  Assimp::Importer importer;
  // No JoinIdenticalVertices (slow on large shared buffers); no FindInvalidData (it would
  // hide NaNs that Validate must report).
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure);
  if (!scene || !scene->mRootNode)
    ThrowFileError(path, std::string("cannot be read as a mesh: ") + importer.GetErrorString());
  TriangleMesh mesh;
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  for (unsigned m = 0; m < scene->mNumMaterials; ++m) {
    TriangleMesh::Material mat;
    mat.diffuse = MaterialColor(scene->mMaterials[m]);
    mat.texture_path = MaterialTexture(scene->mMaterials[m], dir);
    mesh.materials.push_back(mat);
  }
  size_t dropped = 0;
  bool any_colors = false, any_uvs = false, any_groups = false;
  std::map<std::string, int> object_of_key;
  MeshObjects found;
  CollectNode(scene, scene->mRootNode, aiMatrix4x4(), &mesh, &dropped, &any_colors, &any_uvs,
              &any_groups, &object_of_key, &found);
  if (objects) *objects = any_groups || found.names.size() < 2 ? MeshObjects{} : std::move(found);
  if (!any_colors) {
    mesh.vertex_colors.clear();
  } else {
    for (auto& c : mesh.vertex_colors)
      if (c.x() < 0) c = Eigen::Vector3f(0.7f, 0.7f, 0.7f);
  }
  if (!any_uvs) mesh.vertex_uvs.clear();
  if (!any_groups) {
    mesh.triangle_labels.clear();
    mesh.triangle_building_ids.clear();
  }
  if (mesh.materials.empty()) mesh.triangle_materials.clear();
  // Points and lines carry no surface: not part of a triangle mesh, but counted.
  if (dropped > 0) spdlog::warn("{}: skipped {} point/line primitives", path, dropped);
  return mesh;
}

// ---- writing ----

void WriteObj(const std::string& path, const TriangleMesh& mesh) {
  const bool has_c = mesh.vertex_colors.size() == mesh.vertices.size();
  const bool has_uv = mesh.vertex_uvs.size() == mesh.vertices.size();
  const bool has_l = mesh.triangle_labels.size() == mesh.triangles.size();
  const bool has_b = mesh.triangle_building_ids.size() == mesh.triangles.size();
  // Faces grouped by (building, label), in a deterministic order.
  std::map<std::pair<int, int>, std::vector<size_t>> groups;
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    groups[{has_b ? mesh.triangle_building_ids[t] : -1,
            has_l ? static_cast<int>(mesh.triangle_labels[t]) : 0}]
        .push_back(t);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "# offsite mesh: " << mesh.vertices.size() << " vertices, " << mesh.triangles.size()
        << " triangles\n";
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      const auto& v = mesh.vertices[i];
      out << fmt::format("v {:.9g} {:.9g} {:.9g}", v.x(), v.y(), v.z());
      if (has_c) {
        const auto& c = mesh.vertex_colors[i];
        out << fmt::format(" {:.6g} {:.6g} {:.6g}", c.x(), c.y(), c.z());
      }
      out << '\n';
    }
    if (has_uv)
      for (const auto& t : mesh.vertex_uvs) out << fmt::format("vt {:.9g} {:.9g}\n", t.x(), t.y());
    for (const auto& [key, tris] : groups) {
      out << "o " << GroupName(key.first, static_cast<SurfaceLabel>(key.second)) << '\n';
      for (size_t t : tris) {
        const auto& f = mesh.triangles[t];
        if (has_uv)
          out << fmt::format("f {0}/{0} {1}/{1} {2}/{2}\n", f[0] + 1, f[1] + 1, f[2] + 1);
        else
          out << fmt::format("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
      }
    }
  });
}

// Builds an assimp scene: one mesh per (building, label, material), named like the OBJ groups.
void ExportWithAssimp(const std::string& path, const TriangleMesh& mesh, const char* format_id) {
  const bool has_c = mesh.vertex_colors.size() == mesh.vertices.size();
  const bool has_uv = mesh.vertex_uvs.size() == mesh.vertices.size();
  const bool has_l = mesh.triangle_labels.size() == mesh.triangles.size();
  const bool has_b = mesh.triangle_building_ids.size() == mesh.triangles.size();
  const bool has_m = mesh.triangle_materials.size() == mesh.triangles.size() && !mesh.materials.empty();
  std::map<std::tuple<int, int, int>, std::vector<size_t>> groups;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    int mat = has_m ? mesh.triangle_materials[t] : -1;
    if (mat < 0 || mat >= static_cast<int>(mesh.materials.size())) mat = -1;
    groups[{has_b ? mesh.triangle_building_ids[t] : -1,
            has_l ? static_cast<int>(mesh.triangle_labels[t]) : 0, mat}]
        .push_back(t);
  }
  aiScene scene;
  scene.mFlags = 0;
  const unsigned num_mats = static_cast<unsigned>(mesh.materials.size()) + 1;
  scene.mNumMaterials = num_mats;
  scene.mMaterials = new aiMaterial*[num_mats];
  for (unsigned m = 0; m < num_mats; ++m) {
    auto* am = new aiMaterial();
    const Eigen::Vector3f c = m == 0 ? Eigen::Vector3f(0.7f, 0.7f, 0.7f) : mesh.materials[m - 1].diffuse;
    aiColor4D col(c.x(), c.y(), c.z(), 1.f);
    am->AddProperty(&col, 1, AI_MATKEY_COLOR_DIFFUSE);
    am->AddProperty(&col, 1, AI_MATKEY_BASE_COLOR);
    aiString name(m == 0 ? std::string("offsite_default") : fmt::format("material_{}", m - 1));
    am->AddProperty(&name, AI_MATKEY_NAME);
    if (m > 0 && !mesh.materials[m - 1].texture_path.empty()) {
      aiString tex(mesh.materials[m - 1].texture_path);
      am->AddProperty(&tex, AI_MATKEY_TEXTURE_DIFFUSE(0));
    }
    scene.mMaterials[m] = am;
  }
  scene.mNumMeshes = static_cast<unsigned>(groups.size());
  scene.mMeshes = new aiMesh*[scene.mNumMeshes];
  scene.mRootNode = new aiNode("offsite");
  scene.mRootNode->mNumChildren = scene.mNumMeshes;
  scene.mRootNode->mChildren = new aiNode*[scene.mNumMeshes];
  unsigned gi = 0;
  for (const auto& [key, tris] : groups) {
    auto* am = new aiMesh();
    const std::string name = GroupName(std::get<0>(key), static_cast<SurfaceLabel>(std::get<1>(key)));
    am->mName = aiString(name);
    am->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    am->mMaterialIndex = static_cast<unsigned>(std::get<2>(key) + 1);
    std::unordered_map<int, unsigned> remap;
    std::vector<int> used;
    for (size_t t : tris)
      for (int k = 0; k < 3; ++k)
        if (remap.emplace(mesh.triangles[t][k], static_cast<unsigned>(used.size())).second)
          used.push_back(mesh.triangles[t][k]);
    am->mNumVertices = static_cast<unsigned>(used.size());
    am->mVertices = new aiVector3D[used.size()];
    if (has_c) am->mColors[0] = new aiColor4D[used.size()];
    if (has_uv) {
      am->mTextureCoords[0] = new aiVector3D[used.size()];
      am->mNumUVComponents[0] = 2;
    }
    for (size_t i = 0; i < used.size(); ++i) {
      const auto& v = mesh.vertices[used[i]];
      am->mVertices[i] = aiVector3D(v.x(), v.y(), v.z());
      if (has_c) {
        const auto& c = mesh.vertex_colors[used[i]];
        am->mColors[0][i] = aiColor4D(c.x(), c.y(), c.z(), 1.f);
      }
      if (has_uv) am->mTextureCoords[0][i] = aiVector3D(mesh.vertex_uvs[used[i]].x(), mesh.vertex_uvs[used[i]].y(), 0);
    }
    am->mNumFaces = static_cast<unsigned>(tris.size());
    am->mFaces = new aiFace[tris.size()];
    for (size_t j = 0; j < tris.size(); ++j) {
      aiFace& f = am->mFaces[j];
      f.mNumIndices = 3;
      f.mIndices = new unsigned[3];
      for (int k = 0; k < 3; ++k) f.mIndices[k] = remap[mesh.triangles[tris[j]][k]];
    }
    scene.mMeshes[gi] = am;
    auto* node = new aiNode(name);
    node->mParent = scene.mRootNode;
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1]{gi};
    scene.mRootNode->mChildren[gi] = node;
    ++gi;
  }
  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(&scene, format_id);
  if (!blob)
    ThrowFileError(path, fmt::format("assimp could not export '{}': {}", format_id,
                                     exporter.GetErrorString()));
  if (blob->next)
    ThrowFileError(path, fmt::format("format '{}' needs side files; use .glb, .ply or .obj", format_id));
  WriteFileAtomically(
      path,
      [&](std::ostream& out) {
        out.write(static_cast<const char*>(blob->data), static_cast<std::streamsize>(blob->size));
      },
      true);
}

}  // namespace

TriangleMesh ReadMeshFileWithPositions(const std::string& path,
                                       std::vector<Eigen::Vector3d>* positions,
                                       MeshObjects* objects) {
  if (objects) *objects = MeshObjects{};
  std::error_code ec;
  if (!fs::exists(path, ec)) ThrowFileError(path, "no such file");
  if (!fs::is_regular_file(path, ec)) ThrowFileError(path, "not a regular file");
  if (fs::file_size(path, ec) == 0) ThrowFileError(path, "empty file");
  const std::string ext = LowerExtension(path);
  TriangleMesh mesh;
  if (ext == ".ply") {
    mesh = MeshFromPly(path, positions);
  } else if (IsCityJsonFile(path)) {
    CityJsonMesh city = ReadCityJson(path);
    mesh = std::move(city.mesh);
    if (positions) *positions = std::move(city.positions);
    if (objects) *objects = std::move(city.objects);
  } else {
    mesh = MeshFromAssimp(path, objects);
  }
  if (mesh.triangles.empty()) ThrowFileError(path, "the mesh has no faces (triangles)");
  mesh.Validate(path);
  if (positions && positions->size() != mesh.vertices.size()) {
    positions->resize(mesh.vertices.size());
    for (size_t i = 0; i < mesh.vertices.size(); ++i) (*positions)[i] = mesh.vertices[i].cast<double>();
  }
  return mesh;
}

TriangleMesh ReadMeshFile(const std::string& path) { return ReadMeshFileWithPositions(path, nullptr); }

void WriteMeshFile(const std::string& path, const TriangleMesh& mesh) {
  mesh.Validate(path + " (mesh to write)");
  const std::string ext = LowerExtension(path);
  if (ext == ".ply") {
    WriteMeshPly(path, mesh);
  } else if (ext == ".obj") {
    WriteObj(path, mesh);
  } else if (ext == ".glb") {
    ExportWithAssimp(path, mesh, "glb2");
  } else if (ext == ".stl") {
    ExportWithAssimp(path, mesh, "stlb");
  } else {
    ThrowFileError(path, "unsupported mesh extension '" + ext + "' (use .ply, .obj, .glb or .stl)");
  }
}

}  // namespace offsite
