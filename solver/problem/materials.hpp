#pragma once
// Material fields evaluated once per cell and bin, before any sweep.

#include <array>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <vector>

#include "mesh/grid.hpp"
#include "quadrature/product_quadrature.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate {

class MaterialError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Frequency bins: edges, centres and widths.
struct FrequencyBins {
  std::vector<double> edges;
  std::size_t count() const { return edges.size() - 1; }
  double center(std::size_t g) const { return 0.5 * (edges[g] + edges[g + 1]); }
  double width(std::size_t g) const { return edges[g + 1] - edges[g]; }
};

/// Per-bin, per-cell coefficients, stored bin-major ([bin][cell]) so that one sweep of
/// one bin reads contiguous memory in the grid's x-fastest order.
struct MaterialFields {
  std::size_t cells = 0, bins = 0;
  std::vector<double> sigma_a, sigma_s;  // 1/length
  std::vector<double> source;            // bin-integrated radiance-form emission Q * dnu
  std::vector<double> hg_g;              // [cell] Henyey–Greenstein asymmetry, 0 isotropic
  /// Direction-dependent emission [bin][ordinate][cell], empty unless a source uses the
  /// direction; where it is set, `source` is zero (and vice versa).
  std::vector<double> angular_source;
  std::size_t ordinates = 0;
  /// [cell] temperature of thermally emitting cells (NaN elsewhere); its emission
  /// sigma_a B_bin(T) is already part of `source`.
  std::vector<double> temperature;
  bool thermal = false;
  /// Direction-dependent absorption sigma_a(omega) [bin][ordinate][cell], empty unless a
  /// region's sigma_a uses the direction; `sigma_a` then holds its average over the
  /// sphere (for DSA and reports) and thermal emission sigma_a(omega) eta^2 B goes into
  /// `angular_source`, so that an isothermal medium still holds L = eta^2 B.
  std::vector<double> sigma_a_angular;
  /// Direction-dependent scattering coefficient sigma_s(omega) [bin][ordinate][cell]: the
  /// out-scattering of each direction; in-scattering is (1/4 pi) sum_d' w sigma_s(d') psi_d'
  /// (isotropic phase), so photons are conserved. `sigma_s` holds the sphere average.
  std::vector<double> sigma_s_angular;
  std::vector<double> eta;  // [bin][cell] phase index of refraction, 1 by default
  std::vector<double>
      group_index;  // [bin][cell] eta + nu d(eta)/d(nu): group speed c / group_index
  /// eta at the centre of each boundary face cell, [face][bin][face cell] (face cells in
  /// the sweep's order: x faces [k][j], y faces [k][i], z faces [j][i]): what a wall
  /// sees, so that a black wall emits eta_wall^2 B and the index's boundary faces carry
  /// eta_wall^2 (an isotropic wall of radiance eta_wall^2 B is then in equilibrium).
  std::array<std::vector<double>, 6> wall_eta;
  bool graded_index() const;  // eta varies in space (in some bin)
  /// A block of a distributed run whose scene scatters elsewhere: the scattering term is
  /// built here too (zero in-scatter), so that every rank iterates alike.
  bool scattering_elsewhere = false;
  /// A block of a distributed run whose scene's index varies in space, if not in this
  /// block: refraction is built here too (its cells next to another block's may bend
  /// rays, through the faces' shared eta^2), so that every rank iterates alike.
  bool graded_elsewhere = false;
  bool dispersive() const;  // eta varies with frequency

  double at(const std::vector<double>& f, std::size_t bin, std::size_t cell) const {
    return f[bin * cells + cell];
  }
  bool any_scattering() const;
  bool any_anisotropy() const;
  bool any_absorption() const;
  bool any_source() const;
};

/// A spectral radiance field (constant or expression, possibly directional) on every
/// [bin][ordinate][cell], times the bin width: initial conditions of transient runs.
std::vector<double> evaluate_radiance_field(const FieldSpec& spec, const mesh::StructuredGrid& grid,
                                            const FrequencyBins& bins,
                                            const quadrature::ProductQuadrature& quadrature);

/// Applies the regions in order; throws MaterialError naming the field's deck line if
/// an expression evaluates to a negative cross section or a non-finite value.
/// `time`: where the index depends on t (transient problems), its value at that time.
MaterialFields evaluate_materials(const Scene& scene, const mesh::StructuredGrid& grid,
                                  const FrequencyBins& bins,
                                  const quadrature::ProductQuadrature& quadrature,
                                  double time = 0.0);

/// The index of refraction at any point, not only at cell centres: the last region
/// whose shape contains the point and that sets eta (1 where none does), its expression
/// evaluated at the point itself. What curved rays integrate through (solver/rays). Its
/// gradient is the smooth part: a central difference at kGradientStep times the domain's
/// largest extent, one-sided next to a jump between regions (which rays cross by Snell's
/// law, solver/rays/ray_path.hpp). Not re-entrant (an
/// expression's parser keeps its variables): one per thread.
class PointIndex {
 public:
  static constexpr double kGradientStep = 1e-7;
  /// Bin centre `nu`, time `time` (an index that depends on t).
  PointIndex(const Scene& scene, double nu, double time = 0.0);
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  double eta(const glm::dvec3& p) const;
  glm::dvec3 gradient(const glm::dvec3& p) const;
  /// The same constant everywhere: rays are straight.
  bool uniform() const { return uniform_; }

 private:
  struct Regions;
  std::unique_ptr<Regions> regions_;
  double step_ = 0.0;
  int dimension_ = 3;
  bool uniform_ = true;
};

}  // namespace ordinate
