#pragma once
// A camera's image (solver/rays/camera.hpp) as files: NAME_camera_CAMERA.vti (a 2D image,
// cell data `radiance` summed over bins and `radiance_binNNN` per bin where there are
// several) and NAME_camera_CAMERA.png (the summed radiance in a perceptual colour map,
// with a colour bar, its scale and units). Both written atomically.

#include <filesystem>
#include <string>

#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"
#include "solver/rays/camera.hpp"

namespace ordinate::io {

/// Writes both files into `dir`; returns their names.
std::vector<std::string> write_camera(const std::filesystem::path& dir,
                                      const std::string& scene_name, const CameraSpec& camera,
                                      const rays::CameraImage& image, const FrequencyBins& bins,
                                      Units units);

}  // namespace ordinate::io
