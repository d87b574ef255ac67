#pragma once
// Angular redistribution by a graded index: finite-volume fluxes through the faces of
// each (mu, phi) cell of every ordinate,
//   F_face = integral over the face of (g - w (w . g)) . n,   g = grad ln eta,
// done exactly (mu faces: an integral over phi; phi faces: over mu, where
// int dmu / sqrt(1 - mu^2) keeps the poles finite), upwinded by the sign of F. One discrete
// gradient per cell, g = D(eta^2) / (2 eta^2) with D the difference of the face values of
// eta^2 that the spatial fluxes use, makes L = eta^2 B an exact discrete solution once a
// small conservative correction (a graph Poisson solve on the direction grid, done once)
// replaces the cell-average direction of the exact integrals by the ordinate's own.
// The fluxes only move photons between directions: their sum over a cell's directions
// vanishes to round-off.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "mesh/grid.hpp"
#include "quadrature/product_quadrature.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"
#include "solver/sweep/sweep_kernel.hpp"
#include "solver/terms/angular_reconstruction.hpp"
#include "solver/terms/term.hpp"

namespace ordinate {

class Refraction : public Term {
 public:
  /// The one decision: rays bend where the index varies in space, unless the deck turns
  /// refraction off.
  static bool needed(const MaterialFields& m, const Scene& scene) {
    return (m.graded_index() || m.graded_elsewhere) && !scene.refraction_forced_off;
  }

  /// `eta` per [bin][cell], > 0 (a dispersive index bends each bin differently);
  /// `wall_eta` at the boundary faces (MaterialFields::wall_eta).
  Refraction(const mesh::StructuredGrid& grid, const quadrature::ProductQuadrature& quadrature,
             const std::vector<double>& eta, const std::array<std::vector<double>, 6>& wall_eta,
             std::size_t bins, AngularScheme scheme = AngularScheme::second_order);

  /// The faces whose both ends are among `lanes` (ordinates), per receiving lane
  /// (sweep::LaneCouplings), and the lanes' directions in the quadrature's frame.
  struct BatchCoupling {
    std::vector<int> from;  // [kOutflowFaces][lane]
    std::array<std::vector<double>, 3> k;
    std::vector<double> direction;  // [lane][3]
    // Every face of each lane, signed outward and per unit solid angle, as
    // RefractiveBatch::outflow_k: [component][face slot][lane].
    std::array<std::vector<double>, 3> outflow_k;
    sweep::LaneCouplings view() const {
      return {from.data(), {k[0].data(), k[1].data(), k[2].data()}, static_cast<int>(from.size())};
    }
  };
  BatchCoupling couple_within(const std::vector<std::size_t>& lanes) const;
  /// What the batch kernel reads of bin `bin`'s index (the rows are set by the caller).
  void describe(std::size_t bin, sweep::RefractiveBatch& batch) const;
  /// grad ln eta of bin `bin` per cell, [cell][3] in the quadrature's frame.
  const double* gradient(std::size_t bin) const { return fields_[bin].g_frame.data(); }
  /// The direction faces through which the ordinates `lanes` of one batch receive from
  /// other batches (batch_of: each ordinate's batch); faces inside the batch are the
  /// sweep's own.
  struct BatchCrossing {
    std::vector<std::size_t> face, lane, from;  // [crossing] face, receiving lane, sending ordinate
    std::vector<std::size_t> sender_slot;  // [crossing] the face's slot among the sender's faces
    std::vector<double> sign, inv_w;       // toward the lane; 1 / its weight
  };
  BatchCrossing cross_into(const std::vector<std::size_t>& lanes,
                           const std::vector<int>& batch_of) const;
  /// out[c][l] += inflow into lane l from neighbouring directions outside its batch, per
  /// unit solid angle: sum over inflow faces |F| / w_d L[d'][c] (bin `bin`, L
  /// [ordinate][cell] of that bin; out [cell][lane] with `stride` lanes, as the sweep
  /// reads it). Cell by cell, so that each cell's row of `out` is written once.
  /// Second order in angle: `ratio` [crossing] the sending ordinate's mu of cell c at
  /// ratio[e][c * ratio_stride[e]] (AngularReconstruction), scaling each inflow; null: 1.
  void batch_inflow(std::size_t bin, const double* L, const BatchCrossing& crossing,
                    std::size_t stride, double* out, const double* const* ratio = nullptr,
                    const std::size_t* ratio_stride = nullptr) const;
  /// The slot of face `face` among ordinate d's faces (outflow_k's face slot).
  std::size_t slot_of(std::size_t d, std::size_t face) const;
  /// The faces as the reconstruction sees them: index i here is face i of slot_of.
  std::size_t face_count() const { return faces_.size(); }
  std::size_t face_from(std::size_t face) const { return faces_[face].from; }
  std::size_t face_to(std::size_t face) const { return faces_[face].to; }
  /// Every face with its flux integral (what AngularReconstruction is built from).
  std::vector<AngularReconstruction::FaceFlux> face_fluxes() const;
  /// Whether a direction face joins an ordinate of batch a to one of batch b.
  bool couples(const std::vector<int>& batch_of, int a, int b) const;
  std::string name() const override { return "refraction"; }
  std::string reason() const override { return reason_; }
  TermNeeds needs() const override {
    TermNeeds n;
    n.stores_flux = n.couples_ordinates = n.iterates = true;
    return n;
  }

  /// The second-order values of the direction faces, or null where the deck asks for
  /// first-order upwind ones (solver.angular_scheme = "upwind").
  const AngularReconstruction* reconstruction() const {
    return reconstruction_ ? &*reconstruction_ : nullptr;
  }

  /// Largest |sum over directions of the angular fluxes| over cells (round-off check).
  double conservation_defect() const;

 private:
  struct Face {
    std::size_t from, to;     // ordinates: positive flux goes from -> to
    std::array<double, 3> k;  // flux = k . g' (quadrature frame), exact integral + correction
  };
  /// What one bin's index implies (all bins share the direction faces).
  struct IndexField {
    std::vector<double> eta2;
    std::array<std::vector<double>, 3> eta2_face;
    std::vector<double> g_frame;  // [cell][3] grad ln eta in the quadrature's frame
  };
  double flux(const IndexField& field, const Face& f, std::size_t c) const;
  void build_field(IndexField& field, const double* eta,
                   const std::array<std::vector<double>, 6>& wall_eta, std::size_t bin);

  const mesh::StructuredGrid& grid_;
  const quadrature::ProductQuadrature& quadrature_;
  std::vector<Face> faces_;
  std::vector<std::vector<std::size_t>> faces_of_;  // [ordinate] -> face indices
  std::vector<IndexField> fields_;                  // [bin]
  std::optional<AngularReconstruction> reconstruction_;
  std::string reason_;
};

}  // namespace ordinate
