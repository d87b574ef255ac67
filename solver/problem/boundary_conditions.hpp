#pragma once
// Incoming radiance on the six faces of the grid, and the ordering of ordinates that
// lets a reflective face take fresh outflow within one pass.

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "mesh/grid.hpp"
#include "quadrature/product_quadrature.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate {

/// The face an ordinate enters through along `axis`: 2 axis (min side) when it travels
/// in +axis, 2 axis + 1 otherwise.
inline int inflow_face(int axis, const glm::dvec3& omega) {
  return 2 * axis + (omega[axis] > 0.0 ? 0 : 1);
}
inline int outflow_face(int axis, const glm::dvec3& omega) {
  return 2 * axis + (omega[axis] > 0.0 ? 1 : 0);
}

/// Face boundary conditions. Reflective faces read the outflow of the reflected ordinate
/// at the same face; periodic faces read the same ordinate's outflow at the opposite
/// face; grey walls reflect the half-range flux J of their own face's outflow
/// diffusely. Those outflows are stored per [face][bin][ordinate][face cell].
///
/// Isotropic inflow on a quadrature: a face's incoming ordinates carry the half-range
/// flux Q L, Q = sum over them of w |w . n|, which is pi only in the limit (1.2 % more at
/// n_mu = 8). With Scene::exact_inflow_flux every isotropic and thermal inflow is scaled by
/// pi / Q, so that a wall sends in exactly pi L, and a grey wall's reflection is J / Q per
/// ordinate, so that it sends back exactly the (1 - e) J it reflects.
class BoundaryConditions {
 public:
  /// `wall_eta` (MaterialFields::wall_eta): a black wall emits eta_w^2 B into the
  /// medium, eta_w the index at the wall itself.
  /// `time`: where a face's value is an expression in t, the time it is evaluated at (a
  /// transient builds its boundaries again at each time level).
  BoundaryConditions(const Scene& scene, const mesh::StructuredGrid& grid,
                     const quadrature::ProductQuadrature& quadrature, const FrequencyBins& bins,
                     const std::array<std::vector<double>, 6>& wall_eta, double time = 0.0);
  /// Whether some face's value is an expression in t.
  static bool time_dependent(const Scene& scene);

  static std::size_t face_cells(const mesh::StructuredGrid& grid, int axis);
  /// The centre of each face cell of `face` on the face itself, in the sweep's order (x
  /// faces [k][j], y faces [k][i], z faces [j][i]): where face values are evaluated and
  /// wall maps placed.
  static std::vector<glm::dvec3> face_cell_centres(const mesh::StructuredGrid& grid, int face);

  /// Fills `values` with ordinate d's inflow through `face` in bin `bin`. Homogeneous:
  /// isotropic and beam faces give nothing (the error equations of the iterations), a
  /// grey wall only its reflection.
  void inflow(int face, std::size_t bin, std::size_t d, std::span<double> values,
              bool homogeneous) const;
  /// The stored outflows that lagged and reflective faces read, as one flat vector, so
  /// that a Krylov solve can treat them as unknowns.
  std::size_t state_size() const;
  void save_state(double* out) const;
  void load_state(const double* in);
  /// At the start of a pass: what the grey walls reflect in it, from the stored outflow
  /// (the last pass's, or the state a Krylov solve loaded).
  void begin_pass();
  /// Stores ordinate d's outflow through `face` where a condition reads it; returns the
  /// largest change from the stored value.
  double record_outflow(int face, std::size_t bin, std::size_t d, std::span<const double> values);

  /// Groups of ordinates swept one after another; ordinates inside a group are
  /// independent. Groups are ordered so that a face reflective on one side only is
  /// resolved within a pass.
  const std::vector<std::vector<std::size_t>>& sweep_groups() const { return groups_; }
  /// Group indices in stages: the groups of a stage are independent of each other and
  /// may sweep concurrently; stages run in order.
  const std::vector<std::vector<std::size_t>>& sweep_stages() const { return stages_; }
  /// True when some inflow must be lagged from the previous pass (reflective on both
  /// sides of an axis, or periodic), so that even without scattering the sweep iterates.
  bool lagged() const { return lagged_; }
  const std::string& lag_reason() const { return lag_reason_; }
  FaceKind kind(int face) const { return specs_[face].kind; }
  const std::array<BoundarySpec, 6>& specs() const { return specs_; }
  /// True when no face lets photons out or in (all reflective or periodic).
  bool closed() const { return closed_; }
  /// The ordinates that carry a beam on `face` (empty when none): in 2D the two incoming
  /// ordinates of the nearest polar level whose azimuths bracket the beam's, sharing the
  /// flux so that the net flux points exactly the way asked (elsewhere the nearest
  /// ordinate), each with its mirror images across the axes the grid does not resolve (z
  /// in 2D; y and z in 1D), so that no spurious out-of-plane flux appears.
  const std::vector<std::size_t>& beam_ordinates(int face) const { return beam_ordinates_[face]; }
  /// One line per beam: the ordinates chosen, their net direction and its angle to the
  /// direction asked for.
  std::vector<std::string> describe_beams() const;
  /// A warning per beam the ordinates carry (not traced) whose carriers lie more than 3
  /// degrees from its direction in the resolved space: the beam then travels as beams
  /// that far apart. Says what resolution keeps them within 2 degrees.
  std::vector<std::string> beam_warnings() const;
  /// The beams are traced exactly by the first-collision source: their faces bring
  /// nothing into the sweep (the traced uncollided beam scatters into it instead).
  void leave_beams_to_first_collision() { beams_traced_ = true; }
  bool beams_traced() const { return beams_traced_; }
  /// Isotropic walls too (the first-collision source traces them).
  void leave_walls_to_first_collision() { walls_traced_ = true; }
  /// The radiance an isotropic face emits, per bin, at its face cell `cell`, as a ray sees
  /// it: e eta_w^2 B for a wall in a medium of index eta_w (a grey wall's reflection is
  /// not included: the ray integrals refuse grey walls).
  double wall_radiance(int face, std::size_t bin, std::size_t cell) const;
  /// Whether a face is a grey wall (emissivity below 1 in some bin).
  bool grey(int face) const { return !reflected_[face].empty(); }
  bool any_grey() const;
  /// The fraction of the flux reaching `face` in bin `bin` that it sends back: 1 for a
  /// reflective face, 1 - e for a grey wall, 0 otherwise.
  double reflectivity(int face, std::size_t bin) const {
    return specs_[face].kind == FaceKind::reflective ? 1.0
           : grey(face)                              ? reflectivity_[face][bin]
                                                     : 0.0;
  }
  /// pi / Q of a face (see the class comment): what its isotropic inflow is scaled by.
  double inflow_scale(int face) const { return inflow_scale_[face]; }

 private:
  /// A beam on face f: the ordinates that carry it, their radiances and its window.
  void build_beam(int f, const mesh::StructuredGrid& grid);
  /// The direction groups and the stages their reflective faces order them in.
  void build_sweep_order(const Scene& scene);
  std::size_t stored_index(std::size_t bin, std::size_t d) const { return bin * ordinates_ + d; }

  std::array<BoundarySpec, 6> specs_;
  std::array<std::size_t, 6> face_cells_{};
  bool beams_traced_ = false, walls_traced_ = false;
  std::array<std::vector<std::size_t>, 6> beam_ordinates_;
  std::array<std::vector<double>, 6>
      beam_radiance_;  // [ordinate] radiance per unit bin width, 0 off the beam
  std::vector<double> bin_width_;
  std::array<std::vector<double>, 6> stored_;     // [bin][ordinate][face cell], empty when unread
  std::array<std::vector<double>, 6> isotropic_;  // [bin] e L of isotropic faces (e: emissivity)
  /// [bin][face cell] where a face's value varies along it (BoundarySpec::varying): e L of
  /// an isotropic face, or a beam's flux F; empty: uniform.
  std::array<std::vector<double>, 6> along_face_;
  /// Evaluates a face's `varying` value at its face cells' centres, per bin.
  void evaluate_along_face(int f, const Scene& scene, const mesh::StructuredGrid& grid,
                           const FrequencyBins& bins, double time);
  std::array<double, 6> half_range_{};                    // Q: sum over incoming w |w . n|
  std::array<double, 6> inflow_scale_{1, 1, 1, 1, 1, 1};  // pi / Q, or 1
  std::array<std::vector<double>, 6> reflectivity_;       // [bin] 1 - e of grey walls
  std::array<std::vector<double>, 6> reflected_;  // [bin][face cell] (1 - e) J / Q of grey walls
  /// J = sum over the ordinates leaving through `face` of w |w . n| psi, at `cell`.
  double half_range_outflow(int face, std::size_t bin, std::size_t cell) const;
  std::array<std::vector<double>, 6>
      wall_eta2_;  // [bin][face cell] eta^2 of black walls, empty when 1
  std::array<std::vector<char>, 6> beam_lit_;  // [face cell] inside a beam's window, empty: all
  const quadrature::ProductQuadrature& quadrature_;
  std::size_t ordinates_;
  int dimension_;
  std::vector<std::vector<std::size_t>> groups_;
  std::vector<std::vector<std::size_t>> stages_;
  bool lagged_ = false;
  bool closed_ = true;
  std::string lag_reason_;
};

}  // namespace ordinate
