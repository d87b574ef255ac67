#pragma once
// ParaView output: NAME_0000.vti (cell data) and the NAME.pvd collection with real times.

#include <filesystem>
#include <string>

#include "mesh/grid.hpp"
#include "solver/core/materials.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/scene.hpp"

namespace ordinate::io {

/// A cell array written beside the moments, with the line the "units" field gives it.
struct ExtraArray {
  std::string name;
  const std::vector<double>* values;  // one per cell
  std::string units;
};

/// Writes the moments and material fields of one time level; returns the .vti path.
std::filesystem::path write_vti(const std::filesystem::path& dir, const std::string& name, int step, double time,
                                const mesh::StructuredGrid& grid, const MomentFields& moments,
                                const MaterialFields& materials, const FrequencyBins& bins, Units units,
                                const std::vector<ExtraArray>& extra = {});

/// Writes DIR/NAME.pvd listing (time, file) pairs, atomically (temp file + rename).
void write_pvd(const std::filesystem::path& dir, const std::string& name,
               const std::vector<std::pair<double, std::string>>& steps);

/// Names of the units of each written quantity, for FieldData and the summary.
struct UnitNames {
  std::string length, radiance_integrated, energy_density, photon_density, inverse_length;
};
UnitNames unit_names(Units units);

}  // namespace ordinate::io
