#pragma once
// How ordinates are grouped for the sweep, and the one owner of the index formulas of
// the sweep's working arrays.
//
// A batch is a set of ordinates that travel the same way along every axis the grid
// has, so they visit the cells in one order and sweep together, one SIMD lane each
// (sweep_kernel.hpp says why that is fastest). Batches of one stage are independent
// and run in parallel over (bin, batch); stages run one after another so that a face
// reflective on one side reads the outflow of its partners within the same pass.
//
// Arrays of the whole phase space (angular flux, per-ordinate sources and
// coefficients) stay [bin][ordinate][cell] (solver/problem/phase_space.hpp says why): the
// kernel reaches them through one row pointer per lane. The per-batch arrays are
// lane-innermost: face buffers [face cell][lane], bases [term][lane].

#include <cstddef>
#include <vector>

#include "mesh/grid.hpp"
#include "quadrature/product_quadrature.hpp"
#include "solver/sweep/sweep_kernel.hpp"

namespace ordinate {

struct SweepBatch {
  std::vector<std::size_t> ordinates;  // [lane] the real ordinates; lanes past them are padding
  int padded_lanes = 0;                // a multiple of sweep::kLaneWidth
  bool positive[3] = {true, true, true};
  std::vector<double> coefficient[3];  // [padded lane] |omega_a| / d_a; padding copies lane 0
  int lanes() const { return padded_lanes; }
  int real_lanes() const { return static_cast<int>(ordinates.size()); }
  /// A per-ordinate table [ordinate][terms] transposed to [terms][padded lane], zero
  /// in the padding (which therefore carries no source and counts in no moment).
  std::vector<double> by_lane(const std::vector<double>& per_ordinate, int terms) const;
  /// The same table as [padded lane][terms padded to whole registers]: for many terms
  /// (harmonics), the moments of a cell accumulate a register of terms per lane with no
  /// reduction across lanes.
  std::vector<double> by_term(const std::vector<double>& per_ordinate, int terms) const;
  static int padded_terms(int terms) {
    return (terms + sweep::kLaneWidth - 1) / sweep::kLaneWidth * sweep::kLaneWidth;
  }
};

class SweepLayout {
 public:
  /// `groups`: ordinates sharing a sweep direction, in `stages` (indices into groups).
  /// Each group is split into up to `chunks` batches of whole SIMD registers.
  SweepLayout(const mesh::StructuredGrid& grid, const quadrature::ProductQuadrature& quadrature,
              const std::vector<std::vector<std::size_t>>& groups,
              const std::vector<std::vector<std::size_t>>& stages, int chunks);

  const std::vector<SweepBatch>& batches() const { return batches_; }
  /// Batch indices per stage.
  const std::vector<std::vector<std::size_t>>& stages() const { return stages_; }
  int max_lanes() const { return max_lanes_; }
  /// Face buffer of one axis: [face cell][lane], face cells as BoundaryConditions orders them.
  static std::size_t face_index(std::size_t face_cell, int lane, int lanes) {
    return face_cell * static_cast<std::size_t>(lanes) + static_cast<std::size_t>(lane);
  }

 private:
  std::vector<SweepBatch> batches_;
  std::vector<std::vector<std::size_t>> stages_;
  int max_lanes_ = 0;
};

}  // namespace ordinate
