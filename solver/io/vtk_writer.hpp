#pragma once
// ParaView output: NAME_0000.vti (cell data) and the NAME.pvd collection with real times;
// across ranks, NAME_0000.pvti whose pieces NAME_0000_pRRRR.vti each rank writes.

#include <array>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "mesh/grid.hpp"
#include "solver/core/moments.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate::io {

/// A cell array written beside the moments, with the line the "units" field gives it.
struct ExtraArray {
  std::string name;
  const std::vector<double>* values;  // one per cell
  std::string units;
};

/// Writes the moments and material fields of one time level; returns the .vti path.
std::filesystem::path write_vti(const std::filesystem::path& dir, const std::string& name, int step,
                                double time, const mesh::StructuredGrid& grid,
                                const MomentFields& moments, const MaterialFields& materials,
                                const FrequencyBins& bins, Units units,
                                const std::vector<ExtraArray>& extra = {});

/// Which material fields are written one array per bin (they differ between bins
/// somewhere in the scene): decided from the whole scene, so that every piece of a
/// parallel file carries the same arrays. Order: sigma_a, sigma_s, sigma_t, eta, emission.
using BinnedFields = std::array<bool, 5>;
BinnedFields binned_fields(const MaterialFields& whole, const FrequencyBins& bins);

/// One rank's block of a time level, DIR/NAME_NNNN_pRRRR.vti: `grid` the block, `first`
/// the whole grid's index of its first cell (the piece's extent starts there).
struct CellArray {
  std::string name;
  std::vector<std::string> components;  // their names ("X", "Y", "Z"), empty for a scalar
};
struct PieceFile {
  std::string file;
  std::vector<CellArray> arrays;
};
PieceFile write_vti_piece(const std::filesystem::path& dir, const std::string& name, int step,
                          int rank, double time, const mesh::StructuredGrid& grid,
                          const std::array<std::size_t, 3>& first, const MomentFields& moments,
                          const MaterialFields& materials, const BinnedFields& binned,
                          const FrequencyBins& bins, Units units);
/// DIR/NAME_NNNN.pvti over `whole`, listing the pieces (their first cell, their cell
/// counts, their files) and the arrays they carry; returns its path.
struct PieceExtent {
  std::array<std::size_t, 3> first, count;
  std::string file;
};
std::filesystem::path write_pvti(const std::filesystem::path& dir, const std::string& name,
                                 int step, const mesh::StructuredGrid& whole,
                                 const std::vector<PieceExtent>& pieces,
                                 const std::vector<CellArray>& arrays);
/// NAME_NNNN.EXT: a time level's file ("vti", or "pvti" for one in pieces).
std::string level_file(const std::string& name, int step, const char* extension);
/// NAME_NNNN_pRRRR.vti: a piece file's name.
std::string piece_file(const std::string& name, int step, int rank);

/// The comment every NAME.pvd this program writes carries: a run replaces only its own.
inline constexpr const char* kPvdMark = "<!-- written by Ordinate: its time levels -->";
/// Writes DIR/NAME.pvd listing (time, file) pairs, atomically (temp file + rename).
void write_pvd(const std::filesystem::path& dir, const std::string& name,
               const std::vector<std::pair<double, std::string>>& steps);

/// Names of the units of each written quantity, for FieldData and the summary.
struct UnitNames {
  std::string length, radiance_integrated, energy_density, photon_density, inverse_length,
      power_density;
};
UnitNames unit_names(Units units);

}  // namespace ordinate::io
