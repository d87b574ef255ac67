#pragma once
// Upwind sweep of one ordinate through one block of cells.
//
// Discrete relation (per cell, per ordinate, bin-integrated radiance psi):
//   sum_a |omega_a| / d_a (psi_out,a - psi_in,a) + sigma_t psi = q
// closed by psi_out = psi (step) or psi_out = 2 psi - psi_in (diamond, with the
// set-to-zero fixup for negative outflow). The block knows nothing global: it takes its
// inflow faces and returns its outflow faces in the same arrays, so that a domain
// decomposition (KBA pipelining) can hand faces between blocks.

#include <cstddef>

#include <glm/vec3.hpp>

#include "solver/core/scene.hpp"

namespace ordinate::sweep {

/// A block of nx x ny x nz cells, x fastest, with uniform spacing.
struct Block {
  std::size_t nx, ny, nz;
  double dx, dy, dz;
};

/// A graded index seen by one ordinate's sweep. Face values of the radiance are
/// reconstructed in the basic radiance L / eta^2 (eta^2 at the face times the upwind
/// cell's L / eta^2), and the angular redistribution out of this ordinate is a removal;
/// its inflow from neighbouring directions arrives in `angular_source`. With the
/// angular fluxes built from the same eta^2 face values, L = eta^2 B is kept exactly.
struct RefractiveCells {
  const double* eta2_cell;     // [cell]
  const double* eta2_face[3];  // per axis, faces x-fastest: x [nz][ny][nx+1], y [nz][ny+1][nx], z [nz+1][ny][nx]
  const double* angular_removal;  // [cell] outflow of this ordinate through its (mu, phi) faces
};

/// Everything one ordinate's sweep reads and writes. The source at a cell is
/// sum_s source[cell * source_terms + s] * source_basis[s] (angular moments of the
/// emission plus scattering); moments[cell * moment_terms + k] += moment_basis[k] * psi.
struct OrdinateSweep {
  glm::dvec3 omega;
  const double* sigma_t;
  const double* source;
  const double* source_basis;
  int source_terms;
  const double* angular_source;  // [cell] this ordinate's own emission, or nullptr
  double* moments;
  double* angular_flux;  // [cell] psi of this ordinate written back, or nullptr
  const double* moment_basis;
  int moment_terms;
  double* x_face;  // [nz * ny]: inflow on entry, outflow on return
  double* y_face;  // [nz * nx]
  double* z_face;  // [ny * nx]
  const RefractiveCells* refraction = nullptr;  // null: straight rays (the plain kernel)
};

/// Counts what the sweep had to repair.
struct SweepCounters {
  std::size_t negative_fixups = 0;
};

/// Whether diamond repairs negative outflow. The repair makes the sweep nonlinear, so
/// the Krylov operator (applied to vectors of any sign) sweeps without it.
enum class Fixup { on, off };

/// Dispatches to a kernel specialised for the dimension, the scheme and the common term
/// counts (1 and 10 moments, isotropic source), so the innermost loop has no branch on
/// what the scene leaves out.
SweepCounters sweep_block(const Block& block, const OrdinateSweep& sweep, int dimension, SpatialScheme scheme,
                          Fixup fixup = Fixup::on);

/// The graded-index kernel (sweep.refraction set, angular_source required).
SweepCounters sweep_block_refractive(const Block& block, const OrdinateSweep& sweep, int dimension,
                                     SpatialScheme scheme, Fixup fixup = Fixup::on);

}  // namespace ordinate::sweep
