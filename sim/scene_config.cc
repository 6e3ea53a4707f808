#include "sim/scene_config.h"

#include <sstream>

#include "core/config.h"

namespace perch::sim {
namespace {

std::string Number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

void RequirePositive(double value, const std::string& key) {
  core::RequireConfig(value > 0.0, key, "must be positive (got " + Number(value) + ")");
}

void RequireNonNegative(double value, const std::string& key) {
  core::RequireConfig(value >= 0.0, key, "must not be negative (got " + Number(value) + ")");
}

// A [min, max] pair with 0 <= min <= max <= upper.
void RequireRange(const std::vector<double>& range, const std::string& key, double upper = 1e9) {
  core::RequireConfig(
      range.size() == 2, key,
      "must be a [min, max] pair (got " + std::to_string(range.size()) + " values)");
  core::RequireConfig(range[0] >= 0.0 && range[0] <= range[1] && range[1] <= upper, key,
                      "must satisfy 0 <= min <= max <= " + Number(upper) + " (got [" +
                          Number(range[0]) + ", " + Number(range[1]) + "])");
}

void RequireGroups(const std::vector<double>& values, int group, const std::string& key) {
  core::RequireConfig(values.size() % group == 0, key,
                      "must hold groups of " + std::to_string(group) + " numbers (got " +
                          std::to_string(values.size()) + ")");
}

void RequireCount(int count, const std::string& key) {
  core::RequireConfig(count >= 0 && count <= 10000, key,
                      "must be in [0, 10000] (got " + std::to_string(count) + ")");
}

}  // namespace

void TerrainConfig::Validate() const {
  RequirePositive(cell_size_m, "cell_size_m");
  core::RequireConfig(size_x_m >= 4.0 * cell_size_m, "size_x_m",
                      "must be at least 4 cells (got " + Number(size_x_m) + ")");
  core::RequireConfig(size_y_m >= 4.0 * cell_size_m, "size_y_m",
                      "must be at least 4 cells (got " + Number(size_y_m) + ")");
  // 2^28 samples (1 GiB of floats) is far beyond any useful scene.
  core::RequireConfig((size_x_m / cell_size_m) * (size_y_m / cell_size_m) < (1 << 28),
                      "cell_size_m", "gives more than 2^28 height samples");
  RequireNonNegative(relief_m, "relief_m");
  RequirePositive(relief_wavelength_m, "relief_wavelength_m");
  RequireNonNegative(micro_relief_m, "micro_relief_m");
}

void TextureConfig::Validate() const {
  RequirePositive(texel_size_m, "texel_size_m");
  RequirePositive(image_texel_size_m, "image_texel_size_m");
  core::RequireConfig(shading >= 0.0 && shading <= 1.0, "shading",
                      "must be in [0, 1] (got " + Number(shading) + ")");
  core::RequireConfig(sun_elevation_deg > 0.0 && sun_elevation_deg <= 90.0, "sun_elevation_deg",
                      "must be in (0, 90] (got " + Number(sun_elevation_deg) + ")");
}

void ObstacleConfig::Validate() const {
  RequireCount(num_boxes, "num_boxes");
  RequireCount(num_tables, "num_tables");
  RequireCount(num_ramps, "num_ramps");
  RequireCount(num_rock_patches, "num_rock_patches");
  RequireCount(num_vegetation_patches, "num_vegetation_patches");
  RequireCount(num_pads, "num_pads");
  RequireNonNegative(keep_clear_radius_m, "keep_clear_radius_m");
  RequireRange(box_side_m, "box_side_m");
  RequireRange(box_height_m, "box_height_m");
  RequireRange(table_side_m, "table_side_m");
  RequireRange(table_height_m, "table_height_m");
  RequireRange(ramp_length_m, "ramp_length_m");
  RequireRange(ramp_width_m, "ramp_width_m");
  RequireRange(ramp_slope_deg, "ramp_slope_deg", 60.0);
  RequireRange(rock_patch_radius_m, "rock_patch_radius_m");
  RequireRange(rock_height_m, "rock_height_m");
  RequireRange(vegetation_radius_m, "vegetation_radius_m");
  RequireRange(vegetation_height_m, "vegetation_height_m");
  RequireRange(pad_side_m, "pad_side_m");
  RequireGroups(boxes, kBoxValues, "boxes");
  RequireGroups(tables, kBoxValues, "tables");
  RequireGroups(ramps, kRampValues, "ramps");
  RequireGroups(rock_patches, kRockPatchValues, "rock_patches");
  RequireGroups(vegetation, kVegetationValues, "vegetation");
  RequireGroups(pads, kPadValues, "pads");
  for (size_t i = 4; i < ramps.size(); i += kRampValues) {
    core::RequireConfig(ramps[i] > 0.0 && ramps[i] <= 60.0, "ramps",
                        "slope_deg must be in (0, 60] (got " + Number(ramps[i]) + ")");
  }
}

void SceneConfig::Validate() const {
  core::ValidateSection("terrain", terrain);
  core::ValidateSection("texture", texture);
  core::ValidateSection("obstacles", obstacles);
}

void LandingTruthConfig::Validate() const {
  RequirePositive(cell_size_m, "cell_size_m");
  RequirePositive(vehicle_radius_m, "vehicle_radius_m");
  RequireNonNegative(margin_m, "margin_m");
  core::RequireConfig(max_slope_deg > 0.0 && max_slope_deg < 90.0, "max_slope_deg",
                      "must be in (0, 90) (got " + Number(max_slope_deg) + ")");
  RequirePositive(max_roughness_m, "max_roughness_m");
  RequirePositive(max_step_m, "max_step_m");
}

}  // namespace perch::sim
