// The GLSL 4.50 sources of the renderer's programs, and how a program's source text is put
// together: the version line, the variant's defines, the world texture's octave bound and
// the camera code every stage shares. The world texture itself is render/world_texture.h's
// WorldTextureGlsl().
// Internal to render/: only render/*.cc include this header.
#pragma once

#include <string>

namespace offsite {
namespace shaders {

// The most octaves of the world texture's noise a program evaluates (WtFbm's kWtFbmMaxOctaves;
// 4 m down to the finest 3 mm is 8, whatever the texture_scale): the bound of programs that
// do not draw the world texture.
constexpr int kMaxFbmOctaves = 16;

// Camera-space transform and projection (ClipFromCam) shared by every program.
extern const char* const kCamera;
// Mesh programs: the vertex shader, the colour pass's fragment shader and the depth-only
// pass's (MSAA: depth at pixel centres). Variants by MeshDefines.
extern const char* const kMeshVs;
extern const char* const kMeshColorFs;
extern const char* const kDepthOnlyFs;
// Overlays: points (discs) and line segments (quads) made by geometry shaders.
extern const char* const kOverlayVs;
extern const char* const kPointGs;
extern const char* const kLineGs;
extern const char* const kOverlayFs;

// The defines that choose a mesh program's variant: IMAGE_TEXTURE, WORLD_TEXTURE and
// LIGHTING (0 or 1) and FACE_KIND (WorldTextureFace::kind).
std::string MeshDefines(bool image_texture, bool world_texture, bool lighting, int kind = 0);

// What every shader of a program starts with: the version, `defines`, the world texture's
// octave bound `fbm_octaves` (kWtFbmMaxOctaves; fewer than kMaxFbmOctaves unrolls the loop,
// so it must not exit early) and kCamera.
std::string ProgramHead(const std::string& defines, int fbm_octaves);

}  // namespace shaders
}  // namespace offsite
