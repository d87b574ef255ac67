#pragma once
// The one layout of the phase-space arrays: [bin][ordinate][cell], x fastest in a cell
// index. Every index into an angular flux, a per-ordinate source or coefficient, or a
// per-ordinate face array ([bin][ordinate][face cell]) goes through PhaseShape.
//
// Why this order is fastest here: the sweep kernels reach each ordinate's cells through
// one row pointer per SIMD lane (solver/sweep/sweep_kernel.hpp), and the boundary
// conditions, the coupling terms and the time stepper stream over one ordinate's cells,
// so a (bin, ordinate) row must be contiguous; bins outermost let bins coupled in turn
// (the frequency shift) be swept and filled one block at a time. Arrays of one value per
// (bin, cell), such as sigma_t or G, are [bin][cell] (scalar_index). The sweep's own
// per-batch buffers are lane-innermost (solver/sweep/sweep_layout.hpp).

#include <cstddef>

namespace ordinate {

struct PhaseShape {
  std::size_t bins = 0, ordinates = 0, cells = 0;

  std::size_t size() const { return bins * ordinates * cells; }
  /// The (bin, ordinate) rows numbered in storage order.
  std::size_t row_number(std::size_t bin, std::size_t ordinate) const {
    return bin * ordinates + ordinate;
  }
  /// Where the cells of one (bin, ordinate) begin.
  std::size_t row(std::size_t bin, std::size_t ordinate) const {
    return row_number(bin, ordinate) * cells;
  }
  std::size_t index(std::size_t bin, std::size_t ordinate, std::size_t cell) const {
    return row(bin, ordinate) + cell;
  }
  /// Where bin `bin`'s block of ordinates x cells begins.
  std::size_t bin_offset(std::size_t bin) const { return bin * ordinates * cells; }
  /// The values of one bin: ordinates x cells.
  std::size_t bin_size() const { return ordinates * cells; }
  /// [bin][cell]: arrays of one value per bin and cell.
  std::size_t scalar_index(std::size_t bin, std::size_t cell) const { return bin * cells + cell; }
  std::size_t scalar_size() const { return bins * cells; }
};

}  // namespace ordinate
