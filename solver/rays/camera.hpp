#pragma once
// Cameras: the radiance reaching each pixel, along the backward curved ray through it
// (solver/rays/ray_path.hpp), from the general solution of the transport equation along
// a ray (in L~ = L / eta^2, which the index alone leaves unchanged):
//   L~(camera) = integral_0^S e^(-tau(0, t)) q(t) / eta^2 dt + e^(-tau(0, S)) L~_wall,
// t the distance travelled back from the camera, tau the optical depth along the path,
// q = emission + sigma_s G / 4 pi the solved scene's source (isotropic in-scatter from
// the solved incident radiation), per cell: exact for the grid's piecewise-constant
// fields, each cell crossed adding q / (eta^2 sigma_t) (1 - e^(-sigma_t l)) times the
// transmittance so far. The ray ends on a wall (an isotropic one sends L_wall / eta_w^2;
// vacuum and beam faces nothing: a beam is a direction of measure zero) or where the
// transmittance falls below kOpaque; reflective faces mirror it.
//
// Pixels: position + (u - 1/2) width right + (v - 1/2) height up, looking along `look`
// (orthographic), or rays from `position` through a screen of half-width tan(fov / 2)
// (perspective); square pixels. A camera outside the domain sees it through empty space:
// a ray enters where its straight line meets the domain (axes beyond the grid's
// dimension are unbounded), and a pixel whose line misses it is zero. The pixel's value
// is the radiance L = eta^2 L~ with eta where the ray starts in the domain (the camera's
// position inside, the face it enters by outside): the radiance the solver's ordinates
// carry there, since the solver models no refraction at the domain's faces.

#include <cstddef>
#include <string>
#include <vector>

#include "mesh/grid.hpp"
#include "solver/problem/boundary_conditions.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate::rays {

/// The solved scene a camera looks at.
struct CameraScene {
  const Scene& scene;
  const mesh::StructuredGrid& grid;
  const MaterialFields& materials;
  const FrequencyBins& bins;
  const BoundaryConditions& boundaries;
  const std::vector<double>& bin_incident_radiation;  // [bin][cell] G of the solution
};

struct CameraImage {
  int nx = 0, ny = 0;
  std::size_t bins = 0;
  std::vector<double> radiance;  // [bin][row][column], bin-integrated
  std::vector<double> total;     // [row][column], summed over bins
  std::size_t rays = 0, missed = 0, too_long = 0, steps = 0;
  double seconds = 0.0;
};

CameraImage render(const CameraSpec& camera, const CameraScene& scene, int threads);

/// NAME_camera_CAMERA.vti and .png
std::string camera_file(const std::string& scene_name, const std::string& camera,
                        const std::string& extension);

}  // namespace ordinate::rays
