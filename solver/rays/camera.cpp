#include "solver/rays/camera.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <glm/geometric.hpp>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "solver/problem/interruption.hpp"
#include "solver/rays/ray_radiance.hpp"

namespace ordinate::rays {

namespace {

/// Where the straight line from `from` along `dir` first enters the domain's box (the
/// grid's axes only), or nothing when it misses; `from` itself when it is inside.
std::optional<glm::dvec3> entry(const mesh::StructuredGrid& grid, const glm::dvec3& from,
                                const glm::dvec3& dir) {
  double t_in = 0.0, t_out = 1e300;
  for (int a = 0; a < grid.dimension(); ++a) {
    const double lo = grid.lower(a), hi = grid.upper(a);
    if (dir[a] == 0.0) {
      if (from[a] < lo || from[a] > hi) return std::nullopt;
      continue;
    }
    double t0 = (lo - from[a]) / dir[a], t1 = (hi - from[a]) / dir[a];
    if (t0 > t1) std::swap(t0, t1);
    t_in = std::max(t_in, t0);
    t_out = std::min(t_out, t1);
  }
  if (t_in > t_out) return std::nullopt;
  glm::dvec3 p = from + t_in * dir;
  for (int a = 0; a < grid.dimension(); ++a) p[a] = std::clamp(p[a], grid.lower(a), grid.upper(a));
  return p;
}

/// The pixel's ray: its origin and direction.
std::pair<glm::dvec3, glm::dvec3> pixel_ray(const CameraSpec& cam, int column, int row) {
  const glm::dvec3 right = glm::cross(cam.look, cam.up);
  const double u = (column + 0.5) / cam.pixels[0] - 0.5, v = (row + 0.5) / cam.pixels[1] - 0.5;
  const double aspect = static_cast<double>(cam.pixels[1]) / cam.pixels[0];
  if (!cam.perspective)
    return {cam.position + u * cam.width * right + v * cam.width * aspect * cam.up, cam.look};
  const double half = std::tan(0.5 * cam.fov * std::numbers::pi / 180.0);
  return {cam.position,
          glm::normalize(cam.look + 2.0 * u * half * right + 2.0 * v * half * aspect * cam.up)};
}

}  // namespace

std::string camera_file(const std::string& scene_name, const std::string& camera,
                        const std::string& extension) {
  return scene_name + "_camera_" + camera + "." + extension;
}

CameraImage render(const CameraSpec& cam, const CameraScene& in, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  const mesh::StructuredGrid& grid = in.grid;
  const MaterialFields& m = in.materials;
  const std::size_t nb = in.bins.count(), nc = grid.cell_count();
  if (in.bin_incident_radiation.size() != nb * nc)
    throw std::invalid_argument("camera " + cam.name + ": the incident radiation has " +
                                std::to_string(in.bin_incident_radiation.size()) +
                                " values, not one per bin and cell");
  CameraImage image;
  image.nx = cam.pixels[0];
  image.ny = cam.pixels[1];
  image.bins = nb;
  const std::size_t pixels = static_cast<std::size_t>(image.nx) * image.ny;
  image.radiance.assign(nb * pixels, 0.0);
  image.total.assign(pixels, 0.0);
  const RayRadiance radiance(in.scene, grid, m, in.bins, in.boundaries,
                             solved_source(m, in.bin_incident_radiation, true), true);
  std::size_t missed = 0, too_long = 0, steps = 0, paths = 1;
#pragma omp parallel num_threads(threads) reduction(+ : missed, too_long, steps)
  {
    const RayRadiance::Tracers tracers(radiance);
#pragma omp single
    paths = tracers.paths();
    std::vector<double> seen(nb);
#pragma omp for schedule(dynamic, 1)
    for (std::size_t px = 0; px < pixels; ++px) {
      if (stop_requested()) continue;  // interrupted: the image is not written
      const int column = static_cast<int>(px % image.nx), row = static_cast<int>(px / image.nx);
      const auto [origin, direction] = pixel_ray(cam, column, row);
      const std::optional<glm::dvec3> start = entry(grid, origin, direction);
      if (!start) {
        ++missed;
        continue;
      }
      const RayRadiance::Seen ray = radiance.along(tracers, *start, direction, seen.data());
      steps += ray.steps;
      too_long += ray.too_long ? 1 : 0;
      for (std::size_t g = 0; g < nb; ++g) {
        image.radiance[g * pixels + px] = seen[g];
        image.total[px] += seen[g];
      }
    }
  }
  image.rays = pixels * paths;
  image.missed = missed;
  image.too_long = too_long;
  image.steps = steps;
  image.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return image;
}

}  // namespace ordinate::rays
