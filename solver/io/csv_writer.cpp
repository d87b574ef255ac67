#include "solver/io/csv_writer.hpp"

#include <cstdio>
#include <glm/geometric.hpp>
#include <string>

#include "solver/core/probes.hpp"
#include "solver/io/atomic_file.hpp"

namespace ordinate::io {

namespace {

void add(std::string& row, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%s%.17g", row.empty() ? "" : ",", v);
  row += buf;
}

constexpr const char* kTensor[9] = {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"};

}  // namespace

void write_line(const std::filesystem::path& file, const LineSpec& line,
                const mesh::StructuredGrid& grid, const MomentFields& m,
                const FrequencyBins& bins) {
  std::string out = "s,x,y,z,incident_radiation,energy_density,photon_density,F_x,F_y,F_z";
  for (const char* t : kTensor) out += std::string(",P_") + t;
  if (line.per_bin)
    for (std::size_t g = 0; g < bins.count(); ++g) {
      char buf[96];
      std::snprintf(buf, sizeof buf, ",incident_radiation_bin%03zu,energy_density_bin%03zu", g, g);
      out += buf;
    }
  out += '\n';
  const glm::dvec3 step = (line.to - line.from) / static_cast<double>(line.points - 1);
  for (int k = 0; k < line.points; ++k) {
    const glm::dvec3 p = k + 1 == line.points ? line.to : line.from + static_cast<double>(k) * step;
    std::string row;
    add(row, glm::length(p - line.from));
    for (int a = 0; a < 3; ++a) add(row, p[a]);
    const MomentFields at = sample(grid, m, p);
    add(row, at.incident_radiation[0]);
    add(row, at.energy_density[0]);
    add(row, at.photon_density[0]);
    for (double v : at.irradiance) add(row, v);
    for (double v : at.pressure) add(row, v);
    if (line.per_bin)
      for (std::size_t g = 0; g < bins.count(); ++g) {
        add(row, at.bin_incident_radiation[g]);
        add(row, at.bin_energy_density[g]);
      }
    out += row + '\n';
  }
  write_file_atomically(file, out);
}

void write_probe_spectra(const std::filesystem::path& file, const std::vector<glm::dvec3>& probes,
                         const mesh::StructuredGrid& grid, const MomentFields& m,
                         const FrequencyBins& bins) {
  std::string out =
      "probe,x,y,z,bin,nu_low,nu_high,nu_center,incident_radiation,energy_density,"
      "incident_radiation_per_frequency\n";
  for (std::size_t p = 0; p < probes.size(); ++p) {
    const MomentFields at = sample_probe(grid, m, probes[p]);
    for (std::size_t g = 0; g < bins.count(); ++g) {
      std::string row = std::to_string(p + 1);
      for (int a = 0; a < 3; ++a) add(row, probes[p][a]);
      row += "," + std::to_string(g);
      add(row, bins.edges[g]);
      add(row, bins.edges[g + 1]);
      add(row, bins.center(g));
      const double value = at.bin_incident_radiation[g];
      add(row, value);
      add(row, at.bin_energy_density[g]);
      add(row, value / bins.width(g));
      out += row + '\n';
    }
  }
  write_file_atomically(file, out);
}

void write_wall_map(const std::filesystem::path& file, const WallMap& map) {
  std::string out = "x,y,z,incident,leaving,emitted,net_into_wall\n";
  for (std::size_t i = 0; i < map.incident.size(); ++i) {
    std::string row;
    for (int a = 0; a < 3; ++a) add(row, map.centres[i][a]);
    add(row, map.incident[i]);
    add(row, map.leaving[i]);
    add(row, map.emitted[i]);
    add(row, map.net(i));
    out += row + '\n';
  }
  write_file_atomically(file, out);
}

ProbeSample sample_probes(double time, const std::vector<glm::dvec3>& probes,
                          const mesh::StructuredGrid& grid, const MomentFields& m) {
  ProbeSample s{time, {}};
  s.values.reserve(5 * probes.size());
  for (const glm::dvec3& p : probes) {
    const MomentFields at = sample(grid, m, p);
    s.values.push_back(at.incident_radiation[0]);
    s.values.push_back(at.energy_density[0]);
    for (double v : at.irradiance) s.values.push_back(v);
  }
  return s;
}

void write_probe_series(const std::filesystem::path& file, std::size_t probes,
                        const std::vector<ProbeSample>& rows) {
  std::string out = "t";
  for (std::size_t p = 1; p <= probes; ++p)
    for (const char* q : {"incident_radiation", "energy_density", "F_x", "F_y", "F_z"})
      out += ",probe" + std::to_string(p) + "_" + q;
  out += '\n';
  for (const ProbeSample& r : rows) {
    std::string row;
    add(row, r.time);
    for (double v : r.values) add(row, v);
    out += row + '\n';
  }
  write_file_atomically(file, out);
}

}  // namespace ordinate::io
