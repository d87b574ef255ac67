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

#include "solver/rays/ray_path.hpp"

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

/// The face cell (the sweep's order: x faces [k][j], y faces [k][i], z faces [j][i]) of
/// cell c on a face normal to `axis`.
std::size_t face_cell(const mesh::StructuredGrid& grid, std::size_t c, int axis) {
  const std::size_t nx = grid.cells(0), ny = grid.cells(1);
  const std::size_t i = c % nx, j = (c / nx) % ny, k = c / (nx * ny);
  return axis == 0 ? k * ny + j : axis == 1 ? k * nx + i : j * nx + i;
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
  // Per bin and cell: sigma_t and the source of L~, (emission + sigma_s G / 4 pi) / eta^2.
  std::vector<double> sigma_t(nb * nc), source(nb * nc);
  for (std::size_t i = 0; i < nb * nc; ++i) {
    sigma_t[i] = m.sigma_a[i] + m.sigma_s[i];
    source[i] =
        (m.source[i] + m.sigma_s[i] * in.bin_incident_radiation[i] / (4.0 * std::numbers::pi)) /
        (m.eta[i] * m.eta[i]);
  }
  std::array<FaceKind, 6> faces{};
  for (std::size_t f = 0; f < 6; ++f) faces[f] = in.scene.boundaries[f].kind;
  // One path for every bin unless the index depends on frequency.
  const std::size_t paths = m.dispersive() ? nb : 1;
  std::size_t missed = 0, too_long = 0, steps = 0;
#pragma omp parallel num_threads(threads) reduction(+ : missed, too_long, steps)
  {
    std::vector<std::unique_ptr<PointIndex>> index;
    std::vector<std::unique_ptr<RayTracer>> tracer;
    for (std::size_t p = 0; p < paths; ++p) {
      index.push_back(std::make_unique<PointIndex>(in.scene, in.bins.center(p)));
      tracer.push_back(std::make_unique<RayTracer>(grid, *index.back(), faces));
    }
    std::vector<double> transmitted(nb), seen(nb);
#pragma omp for schedule(dynamic, 1)
    for (std::size_t px = 0; px < pixels; ++px) {
      const int column = static_cast<int>(px % image.nx), row = static_cast<int>(px / image.nx);
      const auto [origin, direction] = pixel_ray(cam, column, row);
      const std::optional<glm::dvec3> start = entry(grid, origin, direction);
      if (!start) {
        ++missed;
        continue;
      }
      for (std::size_t p = 0; p < paths; ++p) {
        const std::size_t first = paths == 1 ? 0 : p, last = paths == 1 ? nb : p + 1;
        std::fill(transmitted.begin(), transmitted.end(), 1.0);
        std::fill(seen.begin(), seen.end(), 0.0);
        std::size_t last_cell = 0;
        const RayEnd end = tracer[p]->trace(*start, direction, [&](const RaySegment& s) {
          last_cell = s.cell;
          bool open = false;
          for (std::size_t g = first; g < last; ++g) {
            const double sig = sigma_t[g * nc + s.cell], q = source[g * nc + s.cell];
            const double attenuation = std::exp(-sig * s.length);
            seen[g] += transmitted[g] *
                       (sig * s.length > 1e-8 ? q / sig * (1.0 - attenuation) : q * s.length);
            transmitted[g] *= attenuation;
            open = open || transmitted[g] > kOpaque;
          }
          return open;
        });
        steps += end.steps;
        if (end.kind == RayEnd::Kind::too_long) ++too_long;
        if (end.kind == RayEnd::Kind::face &&
            faces[static_cast<std::size_t>(end.face)] == FaceKind::isotropic) {
          const int axis = end.face / 2;
          const std::size_t fc = face_cell(grid, last_cell, axis),
                            count = BoundaryConditions::face_cells(grid, axis);
          for (std::size_t g = first; g < last; ++g) {
            const double eta_w = m.wall_eta[static_cast<std::size_t>(end.face)][g * count + fc];
            seen[g] +=
                transmitted[g] * in.boundaries.wall_radiance(end.face, g, fc) / (eta_w * eta_w);
          }
        }
        const double eta_view = index[p]->eta(*start);
        for (std::size_t g = first; g < last; ++g) {
          image.radiance[g * pixels + px] = eta_view * eta_view * seen[g];
          image.total[px] += eta_view * eta_view * seen[g];
        }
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
