#pragma once
// Config of a synthetic scene (terrain, ground texture, obstacles) and of its landing truth,
// in the Visit/Validate form of core/config.h.
//
// World frame: z up (gravity along -z), terrain height h(x, y). The terrain is centred on
// the world origin: x in [-size_x_m / 2, size_x_m / 2], likewise y.
//
// Obstacles are placed at random from the scene seed (counts and size ranges below) and/or
// listed explicitly. The config loader has no lists of mappings, so an explicit list is a
// flat list of numbers in fixed-size groups, e.g. two boxes:
//   boxes: [2.0, 3.0, 1.0, 0.8, 0.5, 30.0,   -4.0, 1.0, 2.0, 2.0, 1.0, 0.0]
// Ranges are [min, max] pairs.

#include <string>
#include <vector>

namespace perch::sim {

struct TerrainConfig {
  double size_x_m = 60.0;
  double size_y_m = 60.0;
  double cell_size_m = 0.02;  // spacing of the height samples
  // Large-scale undulation: value noise with this peak amplitude and longest wavelength.
  double relief_m = 0.4;
  double relief_wavelength_m = 20.0;
  // Fine roughness of bare ground everywhere (RMS), well below landing thresholds.
  double micro_relief_m = 0.002;

  template <class V>
  void Visit(V& v) {
    v("size_x_m", size_x_m);
    v("size_y_m", size_y_m);
    v("cell_size_m", cell_size_m);
    v("relief_m", relief_m);
    v("relief_wavelength_m", relief_wavelength_m);
    v("micro_relief_m", micro_relief_m);
  }
  void Validate() const;
};

struct TextureConfig {
  double texel_size_m = 0.01;  // base-level texel of the ground texture
  // Empty: multi-scale procedural texture. Otherwise a grayscale image (any format OpenCV
  // reads) tiled over the terrain with texels of image_texel_size_m.
  std::string image_path;
  double image_texel_size_m = 0.01;
  // Strength of the Lambertian shading baked into the texture (0 = albedo only), which
  // makes slopes and obstacle walls visible.
  double shading = 0.35;
  double sun_elevation_deg = 50.0;
  double sun_azimuth_deg = 30.0;

  template <class V>
  void Visit(V& v) {
    v("texel_size_m", texel_size_m);
    v("image_path", image_path);
    v("image_texel_size_m", image_texel_size_m);
    v("shading", shading);
    v("sun_elevation_deg", sun_elevation_deg);
    v("sun_azimuth_deg", sun_azimuth_deg);
  }
  void Validate() const;
};

// Group sizes of the explicit obstacle lists.
constexpr int kBoxValues = 6;         // x y length width height yaw_deg
constexpr int kRampValues = 6;        // x y length width slope_deg yaw_deg
constexpr int kRockPatchValues = 4;   // x y radius max_rock_height
constexpr int kVegetationValues = 4;  // x y radius height
constexpr int kPadValues = 3;         // x y side

struct ObstacleConfig {
  // Random obstacles (placed without overlap, outside keep_clear_radius_m of the origin).
  int num_boxes = 4;
  int num_tables = 2;
  int num_ramps = 2;
  int num_rock_patches = 3;
  int num_vegetation_patches = 3;
  int num_pads = 3;
  double keep_clear_radius_m = 3.0;  // around the origin (take-off site); 0 disables
  std::vector<double> box_side_m = {0.5, 2.0};
  std::vector<double> box_height_m = {0.2, 1.0};
  std::vector<double> table_side_m = {0.8, 2.0};
  std::vector<double> table_height_m = {0.6, 1.0};
  std::vector<double> ramp_length_m = {2.0, 5.0};
  std::vector<double> ramp_width_m = {1.0, 3.0};
  std::vector<double> ramp_slope_deg = {5.0, 25.0};
  std::vector<double> rock_patch_radius_m = {1.0, 3.0};
  std::vector<double> rock_height_m = {0.05, 0.3};  // range of the tallest rock in a patch
  std::vector<double> vegetation_radius_m = {1.0, 3.0};
  std::vector<double> vegetation_height_m = {0.05, 0.25};
  std::vector<double> pad_side_m = {1.5, 3.0};
  // Explicit obstacles, added after the random ones (groups: see k*Values above).
  std::vector<double> boxes;
  std::vector<double> tables;  // same layout as boxes
  std::vector<double> ramps;
  std::vector<double> rock_patches;
  std::vector<double> vegetation;
  std::vector<double> pads;

  template <class V>
  void Visit(V& v) {
    v("num_boxes", num_boxes);
    v("num_tables", num_tables);
    v("num_ramps", num_ramps);
    v("num_rock_patches", num_rock_patches);
    v("num_vegetation_patches", num_vegetation_patches);
    v("num_pads", num_pads);
    v("keep_clear_radius_m", keep_clear_radius_m);
    v("box_side_m", box_side_m);
    v("box_height_m", box_height_m);
    v("table_side_m", table_side_m);
    v("table_height_m", table_height_m);
    v("ramp_length_m", ramp_length_m);
    v("ramp_width_m", ramp_width_m);
    v("ramp_slope_deg", ramp_slope_deg);
    v("rock_patch_radius_m", rock_patch_radius_m);
    v("rock_height_m", rock_height_m);
    v("vegetation_radius_m", vegetation_radius_m);
    v("vegetation_height_m", vegetation_height_m);
    v("pad_side_m", pad_side_m);
    v("boxes", boxes);
    v("tables", tables);
    v("ramps", ramps);
    v("rock_patches", rock_patches);
    v("vegetation", vegetation);
    v("pads", pads);
  }
  void Validate() const;
};

struct SceneConfig {
  TerrainConfig terrain;
  TextureConfig texture;
  ObstacleConfig obstacles;

  template <class V>
  void Visit(V& v) {
    v("terrain", terrain);
    v("texture", texture);
    v("obstacles", obstacles);
  }
  void Validate() const;
};

// Footprint and thresholds of the ground-truth landing map (see landing_truth.h).
struct LandingTruthConfig {
  double cell_size_m = 0.1;  // rounded to a whole number of terrain cells
  double vehicle_radius_m = 0.3;
  double margin_m = 0.1;  // footprint radius = vehicle_radius_m + margin_m
  double max_slope_deg = 10.0;
  double max_roughness_m = 0.02;
  double max_step_m = 0.05;

  double footprint_radius_m() const { return vehicle_radius_m + margin_m; }

  template <class V>
  void Visit(V& v) {
    v("cell_size_m", cell_size_m);
    v("vehicle_radius_m", vehicle_radius_m);
    v("margin_m", margin_m);
    v("max_slope_deg", max_slope_deg);
    v("max_roughness_m", max_roughness_m);
    v("max_step_m", max_step_m);
  }
  void Validate() const;
};

}  // namespace perch::sim
