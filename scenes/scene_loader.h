// Scene loading: scene.json lookup, mesh files through assimp, procedural generators.
#pragma once

#include <string>
#include <vector>

#include "core/scene.h"

namespace offsite {

// Resolves a scene argument: a benchmark name (scenes/<NAME>/scene.json in the source tree,
// or under $OFFSITE_SCENES), a path to a scene.json or its folder, or a bare mesh file
// (default configuration, name = file stem). Throws naming the argument when none fits.
SceneConfig ResolveScene(const std::string& name_or_path);

// Loads the geometry of a configured scene: reads the mesh (assimp) or runs the generator,
// applies unit scale, up axis and offset, recentres large coordinates (keeping the origin
// in double precision), validates (no faces, NaN/inf, bad indices are errors naming the
// file) and resolves the region of interest.
Scene LoadScene(const SceneConfig& config);
Scene LoadScene(const std::string& name_or_path);

// What a loaded scene came from, for reports: its scene.json, else its mesh file, else
// "generator:<name>".
std::string SceneSource(const SceneConfig& config);

// Reads any assimp-supported mesh file as triangles (no transform applied beyond the
// file's own node transforms). Throws naming the file on failure.
TriangleMesh ReadMeshFile(const std::string& path);
// Writes a mesh by extension (.ply, .obj, .glb, .gltf, .stl, ...) atomically.
void WriteMeshFile(const std::string& path, const TriangleMesh& mesh);

// Names of the procedural generators ("tiny", "ny1", "uk1", ...).
std::vector<std::string> GeneratorNames();

// The folders searched for scene names, in order ($OFFSITE_SCENES, then the source tree's
// scenes/), and the scene.json files directly below them (sorted), for `offsite scene list`.
std::vector<std::string> SceneSearchDirs();
std::vector<std::string> ListSceneFiles();

}  // namespace offsite
