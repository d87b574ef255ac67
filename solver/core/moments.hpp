#pragma once
// Physical moments from the accumulated angular moments of the output sweep.
//   G = sum_g sum_d w_d psi,  u = G / v,  n = sum_g G_g / (h nu_g v),
//   F = sum w omega psi,  P = sum w omega omega psi / v   (so tr P = u exactly), v = c / eta.

#include <cstddef>
#include <memory>
#include <vector>

#include "solver/core/transport_solver.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate {

struct ExactPart;

struct MomentFields;
/// Probe values evaluated at the point itself rather than interpolated (a final gather).
struct ProbeGather {
  virtual ~ProbeGather() = default;
  virtual MomentFields at(const mesh::StructuredGrid& grid, const glm::dvec3& x) const = 0;
};

struct MomentFields {
  std::size_t cells = 0;
  std::vector<double> incident_radiation;      // [cell]
  std::vector<double> energy_density;          // [cell]
  std::vector<double> photon_density;          // [cell]
  std::vector<double> irradiance;              // [cell][3]
  std::vector<double> pressure;                // [cell][9] XX XY XZ YX YY YZ ZX ZY ZZ
  std::vector<double> bin_incident_radiation;  // [bin][cell], filled on request
  std::vector<double> bin_energy_density;      // [bin][cell], filled on request
  /// Net power the matter absorbs per volume, sigma_a G - 4 pi S summed over bins (S the
  /// bin-integrated emission per sr, thermal included): the radiative heat source, which
  /// is -div F in a steady run. Per bin [bin][cell] on request. Empty where sigma_a or the
  /// emission depends on direction (it would need psi itself).
  std::vector<double> radiative_source;
  std::vector<double> bin_radiative_source;
  /// A part of the totals known exactly at any point (the uncollided flux of a
  /// first-collision run): probes and lines evaluate it there instead of interpolating.
  std::shared_ptr<const ExactPart> exact;
  /// Where set, probes take their values from it (sample_probe).
  std::shared_ptr<const ProbeGather> gather;
};

/// `group_index` per [bin][cell]: the group speed is c / n_g, so u = n_g G / c and n, P
/// likewise.
MomentFields compute_moments(const std::vector<double>& raw, const std::vector<double>& group_index,
                             const FrequencyBins& bins, const PhysicalConstants& constants,
                             bool per_bin);

/// Fills m.radiative_source (and per bin where m has per-bin fields) from the raw moments
/// [bin][cell][kOutputMoments] and the coefficients of the same cells.
void add_radiative_source(MomentFields& m, const std::vector<double>& raw,
                          const MaterialFields& materials);

}  // namespace ordinate
