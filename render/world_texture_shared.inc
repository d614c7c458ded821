// The world-space procedural texture and the shading, written once in the common subset of
// GLSL 4.50 and C++17 (see render/glsl_compat.h). world_texture.cc compiles this text as
// C++ (the CPU twin) and also stringizes it into the fragment shader, so both run the same
// function. Rules for this file: no swizzles beyond .x/.y/.z/.w, no out parameters, no arrays,
// float literals with an f suffix, unsigned literals with a u suffix, balanced parentheses,
// and no preprocessor lines (the text becomes one macro argument).
//
// The texture never repeats: every pattern is a hash of integer lattice coordinates of the
// world position (on a plane chosen from the face orientation), so no two places share a
// patch. Octaves finer than about two pixel footprints fade out (like mip-mapping), which
// keeps it free of aliasing at every distance while coarse structure stays the same in
// every view.
OFFSITE_SHARED_SOURCE(

uint WtHash(uint x) {
  x ^= x >> 16u;
  x *= 0x7feb352du;
  x ^= x >> 15u;
  x *= 0x846ca68bu;
  x ^= x >> 16u;
  return x;
}

// Finishes a lattice hash: a value in [0, 2^24) from mixed coordinate bits: one xor-shift-
// multiply round and its high 24 bits, which depend on every input bit. Four of these per
// octave are most of the texture's cost, so the caller scales (WtUnit) or folds the scale
// into its amplitudes (WtFbm). A second round changed no statistic of the texture; a final
// h ^= h >> 12 (dropped) changed only the lowest 12 of the 24 bits.
float WtUnitRaw(uint h) { return float(((h ^ (h >> 15u)) * 0x2c1b3c6du) >> 8u); }

// The same in [0, 1).
float WtUnit(uint h) { return WtUnitRaw(h) * (1.0f / 16777216.0f); }

// A value in [0, 1) for an integer lattice point and a seed.
float WtLattice(int x, int y, int seed) {
  return WtUnit((uint(x) * 0x8da6b343u) ^ (uint(y) * 0xd8163841u) ^ (uint(seed) * 0xcb1ab31fu));
}

// Value noise in [0, 2^24] on the unit lattice, smooth (cubic fade) between lattice points
// (WtUnitRaw's scale: WtFbm folds the 2^-24 into its normalisation).
// `seed_hash` is uint(seed) * 0xcb1ab31fu (the caller steps it from octave to octave).
float WtValueNoiseRaw(float px, float py, uint seed_hash) {
  float fx = floor(px);
  float fy = floor(py);
  uint hx = uint(int(fx)) * 0x8da6b343u;
  uint hy0 = uint(int(fy)) * 0xd8163841u;
  uint hy = hy0 ^ seed_hash;
  uint hy1 = (hy0 + 0xd8163841u) ^ seed_hash;  // (y + 1) * k, one multiplication fewer
  float tx = px - fx;
  float ty = py - fy;
  float ux = tx * tx * (3.0f - 2.0f * tx);
  float uy = ty * ty * (3.0f - 2.0f * ty);
  float a = WtUnitRaw(hx ^ hy);
  float b = WtUnitRaw((hx + 0x8da6b343u) ^ hy);
  float c = WtUnitRaw(hx ^ hy1);
  float d = WtUnitRaw((hx + 0x8da6b343u) ^ hy1);
  return mix(mix(a, b, ux), mix(c, d, ux), uy);
}

// Ratio of successive octave wavelengths; not a power of two, so lattices of different
// octaves never line up.
const float kWtLacunarity = 2.6f;

// The normalisation of WtFbm: the root sum of squared amplitudes of all octaves from
// coarsest_m down to finest_m (a constant of the face, so computed once per vertex).
float WtFbmNorm(float coarsest_m, float finest_m, float gain) {
  float total_sq = 0.0f;
  float amp = 1.0f;
  float wl = coarsest_m;
  for (int i = 0; i < 16; ++i) {
    if (wl < finest_m) break;
    total_sq += amp * amp;
    amp *= gain;
    wl *= 1.0f / kWtLacunarity;
  }
  return sqrt(max(total_sq, 1e-12f));
}

// The weight of the octave of wavelength wl: 1 while it spans four or more pixel footprints
// (fade = 0.5 / footprint), down to 0 at two; 0 too when it is finer than finest_m.
float WtOctaveWeight(float wl, float fade, float finest_m) {
  return wl < finest_m ? 0.0f : clamp(wl * fade - 1.0f, 0.0f, 1.0f);
}

// The number of octaves WtFbm evaluates for these wavelengths at this footprint: those with
// a weight (WtOctaveWeight, as WtFbm tests them).
int WtFbmOctaves(float coarsest_m, float finest_m, float footprint_m) {
  float wl = coarsest_m;
  float fade = 0.5f / footprint_m;
  int n = 0;
  for (int i = 0; i < 16; ++i) {
    if (WtOctaveWeight(wl, fade, finest_m) <= 0.0f) break;
    n += 1;
    wl *= 1.0f / kWtLacunarity;
  }
  return n;
}

// Octaves of value noise with wavelengths from coarsest_m shrinking by kWtLacunarity down to
// finest_m, each octave's amplitude `gain` times the previous one. An octave fades out
// between four and two pixel footprints; finer ones are not evaluated. Divided by `norm`,
// WtFbmNorm of the same octaves (so fading only removes detail, as a mip-map does):
// standard deviation about 0.17 with every octave present; mean 0.
//
// At most kWtFbmMaxOctaves octaves; kWtFbmBreak: whether the loop stops at the first faded-
// out octave. Both are constants of the includer. The CPU twin: 16 and true. A fragment
// shader: the fewest octaves any pixel of its draw batch can need in the current view (the
// Renderer works that out from the batch's point nearest the camera, with WtFbmOctaves) and
// false, so that the loop has a constant trip count and no data-dependent exit and is
// unrolled: llvmpipe runs the loop with the exit about a fifth slower per octave, and an
// unrolled octave costs every pixel, so the bound must be tight. A faded-out octave adds
// exactly 0 (w = 0), so both give the same sum.
float WtFbm(float px, float py, float coarsest_m, float finest_m, float gain, float norm,
            float footprint_m, int seed) {
  float sum = 0.0f;
  float amp = 1.0f;
  float wl = coarsest_m;
  float freq = 1.0f / coarsest_m;
  float fade = 0.5f / footprint_m;
  uint seed_hash = uint(seed) * 0xcb1ab31fu;  // octave i: uint(seed + 101 i) * 0xcb1ab31fu
  for (int i = 0; i < kWtFbmMaxOctaves; ++i) {
    float w = WtOctaveWeight(wl, fade, finest_m);
    if (kWtFbmBreak && w <= 0.0f) break;
    sum += amp * w * (WtValueNoiseRaw(px * freq, py * freq, seed_hash) - 8388608.0f);
    amp *= gain;
    wl *= 1.0f / kWtLacunarity;
    freq *= kWtLacunarity;
    seed_hash += 101u * 0xcb1ab31fu;
  }
  return sum * (1.0f / 16777216.0f) / norm;
}

// Integral over [0, x] of the indicator of lines of width w (cell units) at [k, k + w).
float WtLineIntegral(float x, float w) {
  float fl = floor(x);
  return fl * w + min(x - fl, w);
}

// Fraction of the filter window [x - f/2, x + f/2] (cell units) covered by lines of width w
// centred on the integers: an exactly box-filtered stripe pattern, so thin mortar lines and
// tile gaps fade to their mean cover instead of aliasing.
float WtLineCover(float x, float w, float f) {
  float h = max(f, 1e-4f);
  float a = x + 0.5f * w - 0.5f * h;
  float b = x + 0.5f * w + 0.5f * h;
  return clamp((WtLineIntegral(b, w) - WtLineIntegral(a, w)) / h, 0.0f, 1.0f);
}

// Weight of a per-cell pattern of cell size `cell_m`: 1 while cells span many pixels, 0 once
// a cell is smaller than two footprints.
float WtCellWeight(float cell_m, float footprint_m) {
  return clamp(cell_m / (2.0f * footprint_m) - 1.0f, 0.0f, 1.0f);
}

// Base albedo by surface label for meshes without colours (linear RGB).
vec3 WtDefaultAlbedo(int label) {
  if (label == 1) return vec3(0.30f, 0.30f, 0.28f);  // ground
  if (label == 2) return vec3(0.62f, 0.55f, 0.46f);  // wall
  if (label == 3) return vec3(0.42f, 0.24f, 0.18f);  // roof
  if (label == 4) return vec3(0.45f, 0.42f, 0.40f);  // roof detail
  if (label == 5) return vec3(0.16f, 0.20f, 0.24f);  // window
  if (label == 6) return vec3(0.50f, 0.50f, 0.48f);  // bridge
  if (label == 7) return vec3(0.18f, 0.32f, 0.12f);  // vegetation
  return vec3(0.55f, 0.55f, 0.55f);
}

// The finest wavelength of the noise (m).
const float kWtFinestM = 0.003f;

// What the texture needs of a face that is constant over it (a function of its normal,
// label and building only): computed once per vertex, where the fragment shader would
// compute it for every pixel.
struct WtFace {
  vec3 t;       // surface coordinate axes: (u, v) = (dot(q, t), dot(q, b)) at q = p / scale
  vec3 b;
  vec4 noise;   // coarsest wavelength (m), gain, amplitude, WtFbmNorm; if the face is not grass
  float grass_norm;  // WtFbmNorm with the grass gain (ground faces of grass colour)
  vec4 bond;    // running bond: row height, column width (m), line widths of rows and columns
  vec4 tint;    // cell size of the tint (m), its seed, its amplitude, 0
  int kind;     // 0 plain, 1 brick, 2 roof tiles
  int seed;     // noise seed
};

// The noise's coarsest wavelength (m) and gain on a face of this label and pattern (kind).
float WtNoiseCoarsest(int label, int kind) {
  bool ground = label == 1 || label == 7;
  return ground ? 4.0f : (kind != 0 || label == 5 ? 2.0f : 3.0f);
}
float WtNoiseGain(int label, int kind) {
  return label == 7 ? 1.15f : (label == 5 ? 1.0f : (kind != 0 ? 1.05f : 1.1f));
}

// The face constants for unit normal n (on the side seen), label and pattern `kind` (as
// WtFaceOf decides it), given the two noise normalisations (WtFbmNorm with the face's gain
// and with the grass gain): the renderer works out the kind and the normalisations once per
// face on the CPU, so that its vertex shader runs no loops and no hash.
WtFace WtFaceOfKind(vec3 n, int label, int kind, float norm, float grass_norm) {
  WtFace f;
  // 2-D coordinates on the surface, projected by face orientation: near-horizontal faces use
  // world (x, y), so terrain and flat roofs are seamless; other faces use (along the face
  // horizontally, up the slope), so courses of bricks and rows of tiles stay level.
  if (abs(n.z) > 0.9f) {
    f.t = vec3(1.0f, 0.0f, 0.0f);
    f.b = vec3(0.0f, 1.0f, 0.0f);
  } else {
    f.t = normalize(vec3(-n.y, n.x, 0.0f));
    f.b = cross(n, f.t);
  }
  bool brick = kind == 1;
  bool patterned = kind != 0;
  // One noise sum, its parameters by surface: stains and grain on plaster, concrete and
  // roofing; asphalt speckle on the ground (grass: see WtFaceAlbedo); faint on glass.
  float amp = label == 7 ? 1.4f : (label == 5 ? 0.6f : (patterned ? 0.8f : 1.2f));
  f.noise = vec4(WtNoiseCoarsest(label, kind), WtNoiseGain(label, kind), amp, norm);
  f.grass_norm = grass_norm;
  // One running-bond pattern: brick courses (lighter mortar) or rows of roof tiles
  // (shadowed gaps).
  f.bond = brick ? vec4(0.075f, 0.24f, 0.16f, 0.05f) : vec4(0.30f, 0.22f, 0.12f, 0.06f);
  f.tint = brick ? vec4(0.075f, 7.0f, 0.35f, 0.0f) : vec4(0.22f, 19.0f, 0.40f, 0.0f);
  f.kind = kind;
  f.seed = 13 + 4 * label;
  return f;
}

// The face constants for unit normal n (on the side seen), label and building id (-1 for
// none). Walls of one building in three are brick, the others plaster; sloped roofs have
// tiles.
WtFace WtFaceOf(vec3 n, int label, int building_id) {
  uint style = building_id >= 0 ? WtHash(uint(building_id) * 0x9e3779b9u) % 3u : 1u;
  bool brick = label == 2 && style == 0u && abs(n.z) <= 0.9f;
  bool tiles = label == 3 && abs(n.z) <= 0.97f;
  int kind = brick ? 1 : (tiles ? 2 : 0);
  float coarsest = WtNoiseCoarsest(label, kind);
  return WtFaceOfKind(n, label, kind, WtFbmNorm(coarsest, kWtFinestM, WtNoiseGain(label, kind)),
                      WtFbmNorm(coarsest, kWtFinestM, 1.15f));
}

// The textured albedo at world point p of face f (WtFaceOf) of kind `kind` (f.kind; the
// fragment shader passes it as a constant of the program variant, so that a plain face's
// program has no pattern code at all) with label `label`, base albedo `base` (linear RGB),
// pixel footprint on the surface footprint_m (metres per pixel), a scale multiplying every
// wavelength and a contrast multiplying every amplitude.
//
// Written without branches (parameters are selected instead): llvmpipe runs both sides of a
// branch, so every pixel pays for one noise sum and at most one pattern (none with kind 0).
vec3 WtFaceAlbedo(vec3 p, WtFace f, int kind, int label, vec3 base, float footprint_m,
                  float scale, float contrast) {
  vec3 q = p / scale;
  float fp = max(footprint_m / scale, 1e-5f);
  float u = dot(q, f.t);
  float v = dot(q, f.b);
  bool brick = kind == 1;
  bool tiles = kind == 2;
  // Grass by label, or ground of a green base colour (which may vary over the face).
  bool grass = label == 7 || (label == 1 && base.y > 1.15f * base.x && base.y > 1.15f * base.z);
  float gain = grass ? 1.15f : f.noise.y;
  float amp = grass ? 1.4f : f.noise.z;
  float norm = grass ? f.grass_norm : f.noise.w;
  float noise = WtFbm(u, v, f.noise.x, kWtFinestM, gain, norm, fp, f.seed);
  // The running bond, box-filtered so that it fades to its mean where too fine to show.
  float row = v / f.bond.x;
  float row_i = floor(row);
  float col = u / f.bond.y + 0.5f * float(int(row_i) & 1);
  float line_row = WtLineCover(row, f.bond.z, fp / f.bond.x);
  float line_col = WtLineCover(col, f.bond.w, fp / f.bond.y);
  float tint = (WtLattice(int(floor(col)), int(row_i), int(f.tint.y)) - 0.5f) *
               WtCellWeight(f.tint.x, fp);
  vec3 bricks = mix(base * (1.0f + contrast * f.tint.z * tint), vec3(0.58f, 0.56f, 0.52f),
                    0.85f * (1.0f - (1.0f - line_row) * (1.0f - line_col)));
  vec3 roof_tiles = base * ((1.0f - 0.45f * line_row) * (1.0f - 0.30f * line_col) *
                            (1.0f + contrast * f.tint.z * tint));
  vec3 albedo = brick ? bricks : (tiles ? roof_tiles : base);
  albedo *= 1.0f + contrast * amp * noise;
  if (grass) albedo.y *= 1.0f + contrast * 0.4f * noise;
  return clamp(albedo, 0.0f, 1.0f);
}

// The textured albedo at world point p on a face with unit normal n (either side), label and
// building id (-1 for none), base albedo `base` (linear RGB), pixel footprint on the surface
// footprint_m (metres per pixel), a scale multiplying every wavelength and a contrast
// multiplying every amplitude: WtFaceAlbedo of WtFaceOf.
vec3 WtAlbedo(vec3 p, vec3 n, int label, int building_id, vec3 base, float footprint_m,
              float scale, float contrast) {
  WtFace f = WtFaceOf(n, label, building_id);
  return WtFaceAlbedo(p, f, f.kind, label, base, footprint_m, scale, contrast);
}

// Diffuse sun plus sky ambient (brighter on faces looking up): the light on a face with unit
// normal n on the side being seen; sun_dir points towards the sun. No specular: nothing
// depends on the view.
float WtLight(vec3 n, vec3 sun_dir, float sun, float ambient) {
  float ndl = max(dot(n, sun_dir), 0.0f);
  float sky = ambient * (0.8f + 0.2f * n.z);
  return sky + sun * ndl;
}

// The shaded colour of albedo on that face (the fragment shader multiplies by its face's
// WtLight, worked out per vertex).
vec3 WtShade(vec3 albedo, vec3 n, vec3 sun_dir, float sun, float ambient) {
  return albedo * WtLight(n, sun_dir, sun, ambient);
}

// The simulated camera's response: gamma 2 (a square root), close to sRGB and one
// instruction where pow() is dozens in llvmpipe. Image textures are decoded with its inverse.
vec3 WtEncode(vec3 c) {
  vec3 x = clamp(c, 0.0f, 1.0f);
  return vec3(sqrt(x.x), sqrt(x.y), sqrt(x.z));
}

// The sky (linear RGB): one flat colour, featureless so that nothing matches on it.
vec3 WtSky() { return vec3(0.50f, 0.64f, 0.84f); }

)
