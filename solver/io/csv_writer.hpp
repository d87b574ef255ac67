#pragma once
// The CSV files a run writes beside its .pvd: line-outs, probe spectra and, in transient
// runs, probe time series. One header row, then numbers ("%.17g": what was computed).

#include <filesystem>
#include <string>
#include <vector>

#include "mesh/grid.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/wall_fluxes.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate::io {

/// The file names, one place for the writer and for the check that a run would not
/// overwrite a file it did not write.
inline std::string line_file(const std::string& problem, const LineSpec& line) {
  return problem + "_line_" + line.name + ".csv";
}
inline std::string probe_spectra_file(const std::string& problem) {
  return problem + "_probe_spectra.csv";
}
inline std::string probe_series_file(const std::string& problem) {
  return problem + "_probe_series.csv";
}
inline std::string wall_map_file(const std::string& problem, int face) {
  return problem + "_wall_" + kFaceNames[static_cast<std::size_t>(face)] + ".csv";
}

/// NAME_wall_FACE.csv: per face cell its centre x, y, z and the fluxes per unit area
/// incident on the wall, leaving it, emitted by it, and net into it (incident - leaving).
void write_wall_map(const std::filesystem::path& file, const WallMap& map);

/// NAME_line_LINE.csv: per point the distance s from `from`, x, y, z, and G, u, n, F, P
/// interpolated there (multilinear between cell centres), then G and u of each bin
/// when the line asks (`moments` must then hold the per-bin fields).
void write_line(const std::filesystem::path& file, const LineSpec& line,
                const mesh::StructuredGrid& grid, const MomentFields& moments,
                const FrequencyBins& bins);

/// NAME_probe_spectra.csv: per probe and bin the bin's edges and centre, its G and u at
/// the probe, and G per unit frequency (G / bin width).
void write_probe_spectra(const std::filesystem::path& file, const std::vector<glm::dvec3>& probes,
                         const mesh::StructuredGrid& grid, const MomentFields& moments,
                         const FrequencyBins& bins);

/// One time level of the probe series: G, u and F at each probe.
struct ProbeSample {
  double time;
  std::vector<double> values;  // per probe: G, u, F_x, F_y, F_z
};
ProbeSample sample_probes(double time, const std::vector<glm::dvec3>& probes,
                          const mesh::StructuredGrid& grid, const MomentFields& moments);

/// NAME_probe_series.csv: one row per time level (the initial state and every step).
void write_probe_series(const std::filesystem::path& file, std::size_t probes,
                        const std::vector<ProbeSample>& rows);

}  // namespace ordinate::io
