// Building recipes on top of MeshBuilder, shared by the procedural benchmark scenes:
// flat-roofed blocks with parapets and roof clutter, stacked towers with setbacks, gable-
// and hip-roofed houses with chimneys, terraced rows.
#pragma once

#include <string>
#include <vector>

#include "core/json_io.h"
#include "scenes/procedural_builder.h"

namespace offsite {
namespace procedural {

// Options shared by every generator (scene.json "generator": {"params": {...}}).
struct CommonParams {
  bool windows = true;        // recessed windows on facades (most of the triangles)
  double ground_tile_m = 25;  // metres, ground triangulation tile
  bool Check() const { return ground_tile_m > 1; }
};
// Reads the common keys from `r` (the caller reads its own and calls r.Finish()).
void ReadCommonParams(StrictJson* r, CommonParams* p);

// One storey-stack of a tower: footprint and top height (base = previous tier's top).
struct Tier {
  Polygon footprint;
  double top_z_m = 0;
};

// A flat-roofed prism from z0 to top_z with facade windows, an optional parapet and
// `clutter` roof boxes (AC units, stair housings), placed at random inside the roof.
void FlatBlock(MeshBuilder* b, const Polygon& footprint, double z0, double top_z,
               double parapet_m, int clutter, int building, const Palette& pal,
               const FacadeStyle& facade, Random* rng, bool on_ground = true);
// A tower of tiers standing on the ground (each tier narrower, sitting on the one below);
// the exposed part of each lower tier's roof gets a parapet-free terrace.
void SteppedTower(MeshBuilder* b, const std::vector<Tier>& tiers, double parapet_m,
                  int clutter_top, int building, const Palette& pal, const FacadeStyle& facade,
                  Random* rng);
// A building of stacked tiers where an upper tier may overhang the lower one as well as
// step back from it (caves, arcades, cantilevers): walls per tier, terraces where the lower
// tier sticks out (roof, up), ceilings where the upper one does (wall label, facing down),
// a parapet and roof units on the top tier only.
void LayeredBlock(MeshBuilder* b, const std::vector<Tier>& tiers, double parapet_m, int clutter,
                  int building, const Palette& pal, const FacadeStyle& facade, Random* rng);
// Roof boxes at random positions fully inside `area` (shrunk by margin_m), at height z.
// Returns how many were placed.
int RoofClutter(MeshBuilder* b, const Polygon& area, double z, int count, double margin_m,
                int building, const Rgb& color, Random* rng);
// A pitched-roof house: walls to wall_h, gable or hip roof with overhang, optional chimney.
void House(MeshBuilder* b, const Rect& r, double wall_h, double rise_m, bool hip, bool chimney,
           int building, const Palette& pal, const FacadeStyle& facade, Random* rng);
// A terrace of `count` houses of width house_w_m along r.u (one building: shared walls),
// one continuous gable roof, chimneys on the party walls, colours varying per house.
void TerraceRow(MeshBuilder* b, const Rect& r, int count, double wall_h, double rise_m,
                int building, const Palette& pal, const FacadeStyle& facade, Random* rng);

// Low surroundings on a jittered grid of grid_m cells over the ROI (kept 5 m from its
// edge): gable- and hip-roofed houses and low flat blocks up to max_top_m, skipping cells
// that come within 6 m of any keep_out polygon. Returns how many buildings it placed.
int Surroundings(MeshBuilder* b, const Roi& roi, const std::vector<Polygon>& keep_out,
                 double grid_m, double max_top_m, double fill, const FacadeStyle& facade,
                 Random* rng);

}  // namespace procedural
}  // namespace offsite
