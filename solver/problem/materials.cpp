#include "solver/problem/materials.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>

#include "solver/problem/field_evaluator.hpp"
#include "solver/problem/phase_space.hpp"
#include "solver/problem/planck.hpp"

namespace ordinate {
namespace {

/// eta at the centre of every boundary face cell (MaterialFields::wall_eta): the region of
/// the cell next to the wall, its expression evaluated at the wall itself.
std::array<std::vector<double>, 6> wall_index(const Scene& scene, const mesh::StructuredGrid& grid,
                                              const FrequencyBins& bins,
                                              const std::vector<double>& eta, double time) {
  std::array<std::vector<double>, 6> wall;
  const auto n = grid.cell_counts();
  const std::size_t nc = grid.cell_count();
  for (int f = 0; f < 2 * grid.dimension(); ++f) {
    const int axis = f / 2;
    const std::size_t layer = f % 2 ? n[axis] - 1 : 0;
    const double plane = f % 2 ? grid.upper(axis) : grid.lower(axis);
    std::vector<std::size_t> cells;  // the cell next to each face cell, in the sweep's order
    for (std::size_t k = 0; k < n[2]; ++k)
      for (std::size_t j = 0; j < n[1]; ++j)
        for (std::size_t i = 0; i < n[0]; ++i) {
          const std::size_t ijk[3] = {i, j, k};
          if (ijk[axis] == layer) cells.push_back(grid.index(i, j, k));
        }
    std::vector<double>& w = wall[static_cast<std::size_t>(f)];
    w.resize(bins.count() * cells.size());
    for (std::size_t g = 0; g < bins.count(); ++g)
      for (std::size_t i = 0; i < cells.size(); ++i)
        w[g * cells.size() + i] = eta[g * nc + cells[i]];
    for (const RegionSpec& r : scene.regions) {
      if (!r.eta || (!r.eta->is_expression() && !r.eta->sampled))
        continue;  // a constant: the cell's value
      FieldEvaluator eval(*r.eta, time);
      for (std::size_t i = 0; i < cells.size(); ++i) {
        const std::size_t c = cells[i];
        const glm::dvec3 centre = grid.cell_center(c % n[0], (c / n[0]) % n[1], c / (n[0] * n[1]));
        if (!r.shape.contains(centre, grid.dimension())) continue;
        glm::dvec3 p = centre;
        p[axis] = plane;
        for (std::size_t g = 0; g < bins.count(); ++g) {
          const double e = eval(p, bins.center(g));
          if (!(e > 0.0) || !std::isfinite(e))
            throw MaterialError(
                r.eta->origin + ": index " + std::to_string(e) + " at the wall point (" +
                std::to_string(p.x) + ", " + std::to_string(p.y) + ", " + std::to_string(p.z) +
                "), nu = " + std::to_string(bins.center(g)) + " must be finite and > 0");
          w[g * cells.size() + i] = e;
        }
      }
    }
    if (const auto& shared = scene.shared_face_eta[static_cast<std::size_t>(f)]; !shared.empty())
      w = shared;
  }
  return wall;
}

struct FieldTarget {
  std::vector<double>& values;
  bool non_negative;
  bool times_width;  // bin-integrated quantities (sources) carry the bin width
};

void check_value(double v, const FieldSpec& spec, const glm::dvec3& p, double nu,
                 bool non_negative) {
  if (std::isfinite(v) && (!non_negative || v >= 0.0)) return;
  throw MaterialError(spec.origin + ": value " + std::to_string(v) + " at (" + std::to_string(p.x) +
                      ", " + std::to_string(p.y) + ", " + std::to_string(p.z) +
                      "), nu = " + std::to_string(nu) +
                      (non_negative ? " must be finite and >= 0" : " must be finite"));
}

/// The cells a region's surface cuts (ascending), with their shares: where its cover
/// differs from "wholly, where the shape holds the cell centre". Found once per region
/// (the sampled shares are what cost); empty where the scene goes by cell centres.
struct CutCells {
  std::vector<std::size_t> cells;
  std::vector<ShapeSpec::Share> shares;
};

CutCells cut_cells(const RegionSpec& region, const mesh::StructuredGrid& grid, bool fractions) {
  CutCells cut;
  if (!fractions || region.shape.kind == ShapeKind::everywhere) return cut;
  const int dim = grid.dimension();
  glm::dvec3 half{0.0};
  for (int a = 0; a < dim; ++a) half[a] = 0.5 * grid.spacing(a);
  for (std::size_t k = 0; k < grid.cells(2); ++k)
    for (std::size_t j = 0; j < grid.cells(1); ++j)
      for (std::size_t i = 0; i < grid.cells(0); ++i) {
        const glm::dvec3 p = grid.cell_center(i, j, k);
        const ShapeSpec::Share share = region.shape.share_of_cell(p - half, p + half, dim);
        const double by_centre = region.shape.contains(p, dim) ? 1.0 : 0.0;
        if (share.fraction != by_centre) {
          cut.cells.push_back(grid.index(i, j, k));
          cut.shares.push_back(share);
        }
      }
  return cut;
}

/// Calls fn(cell, point, fraction) for every cell the region covers: wholly where the
/// shape holds the cell centre, except in the `cut` cells, which it covers by their
/// share (fields evaluated at the centroid of the covered part).
template <class CellFn>
void for_region_cells(const RegionSpec& region, const mesh::StructuredGrid& grid,
                      const CutCells& cut, CellFn fn) {
  const int dim = grid.dimension();
  std::size_t next = 0;
  for (std::size_t k = 0; k < grid.cells(2); ++k)
    for (std::size_t j = 0; j < grid.cells(1); ++j)
      for (std::size_t i = 0; i < grid.cells(0); ++i) {
        const std::size_t c = grid.index(i, j, k);
        if (next < cut.cells.size() && cut.cells[next] == c) {
          const ShapeSpec::Share& share = cut.shares[next++];
          if (share.fraction > 0.0) fn(c, share.centroid, share.fraction);
          continue;
        }
        const glm::dvec3 p = grid.cell_center(i, j, k);
        if (region.shape.contains(p, dim)) fn(c, p, 1.0);
      }
}

/// A region's value v over the fraction f of a cell, the value under it over the rest.
inline void mix(double& target, double v, double f) {
  target = f == 1.0 ? v : (1.0 - f) * target + f * v;
}

void apply(const FieldSpec& spec, const RegionSpec& region, const mesh::StructuredGrid& grid,
           const FrequencyBins& bins, FieldTarget target, double time, const CutCells& cut) {
  FieldEvaluator eval(spec, time);
  const std::size_t nc = grid.cell_count();
  for_region_cells(region, grid, cut, [&](std::size_t c, const glm::dvec3& p, double f) {
    for (std::size_t g = 0; g < bins.count(); ++g) {
      const double v = eval(p, bins.center(g));
      check_value(v, spec, p, bins.center(g), target.non_negative);
      mix(target.values[g * nc + c], target.times_width ? v * bins.width(g) : v, f);
    }
  });
}

void apply_directional(const FieldSpec& spec, const RegionSpec& region,
                       const mesh::StructuredGrid& grid, const FrequencyBins& bins,
                       const quadrature::ProductQuadrature& quad, MaterialFields& m, double time,
                       const CutCells& cut) {
  FieldEvaluator eval(spec, time);
  const std::size_t nc = grid.cell_count(), nd = quad.size();
  const PhaseShape shape{bins.count(), nd, nc};
  for_region_cells(region, grid, cut, [&](std::size_t c, const glm::dvec3& p, double f) {
    for (std::size_t g = 0; g < bins.count(); ++g) {
      mix(m.source[g * nc + c], 0.0, f);
      for (std::size_t d = 0; d < nd; ++d) {
        const double v = eval(p, bins.center(g), &quad[d]);
        check_value(v, spec, p, bins.center(g), false);
        mix(m.angular_source[shape.index(g, d, c)], v * bins.width(g), f);
      }
    }
  });
}

/// A coefficient per [bin][ordinate][cell] where the region holds, and its average over
/// the sphere per [bin][cell].
void apply_per_direction(const FieldSpec& spec, const RegionSpec& region,
                         const mesh::StructuredGrid& grid, const FrequencyBins& bins,
                         const quadrature::ProductQuadrature& quad, double time,
                         const CutCells& cut, std::vector<double>& per_direction,
                         std::vector<double>& mean_out) {
  FieldEvaluator eval(spec, time);
  const std::size_t nd = quad.size(), nc = grid.cell_count();
  const PhaseShape shape{bins.count(), nd, nc};
  for_region_cells(region, grid, cut, [&](std::size_t c, const glm::dvec3& p, double f) {
    for (std::size_t g = 0; g < bins.count(); ++g) {
      double mean = 0.0;
      for (std::size_t d = 0; d < nd; ++d) {
        const double v = eval(p, bins.center(g), &quad[d]);
        check_value(v, spec, p, bins.center(g), true);
        mix(per_direction[shape.index(g, d, c)], v, f);
        mean += quad[d].weight * v / (4.0 * std::numbers::pi);
      }
      mix(mean_out[g * nc + c], mean, f);
    }
  });
}

}  // namespace

std::vector<double> evaluate_radiance_field(const FieldSpec& spec, const mesh::StructuredGrid& grid,
                                            const FrequencyBins& bins,
                                            const quadrature::ProductQuadrature& quad) {
  FieldEvaluator eval(spec);
  const std::size_t nc = grid.cell_count(), nd = quad.size();
  const PhaseShape shape{bins.count(), nd, nc};
  std::vector<double> out(shape.size());
  RegionSpec everywhere;
  for_region_cells(everywhere, grid, CutCells{}, [&](std::size_t c, const glm::dvec3& p, double) {
    for (std::size_t g = 0; g < bins.count(); ++g)
      for (std::size_t d = 0; d < nd; ++d) {
        const double v = eval(p, bins.center(g), &quad[d]);
        check_value(v, spec, p, bins.center(g), true);
        out[shape.index(g, d, c)] = v * bins.width(g);
      }
  });
  return out;
}

bool MaterialFields::graded_index() const {
  for (std::size_t g = 0; g < bins; ++g) {
    const auto [lo, hi] =
        std::minmax_element(eta.begin() + g * cells, eta.begin() + (g + 1) * cells);
    if (*hi - *lo > 1e-14 * *hi) return true;
  }
  return false;
}

bool MaterialFields::dispersive() const {
  for (std::size_t i = 0; i < eta.size(); ++i)
    if (std::abs(group_index[i] - eta[i]) > 1e-12 * eta[i]) return true;
  return false;
}

bool MaterialFields::any_scattering() const {
  return std::any_of(sigma_s.begin(), sigma_s.end(), [](double v) { return v > 0.0; });
}
bool MaterialFields::any_absorption() const {
  return std::any_of(sigma_a.begin(), sigma_a.end(), [](double v) { return v > 0.0; });
}
bool MaterialFields::any_source() const {
  auto nonzero = [](double v) { return v != 0.0; };
  return std::any_of(source.begin(), source.end(), nonzero) ||
         std::any_of(angular_source.begin(), angular_source.end(), nonzero);
}
bool MaterialFields::any_anisotropy() const {
  for (std::size_t c = 0; c < cells; ++c) {
    if (hg_g[c] == 0.0) continue;
    for (std::size_t g = 0; g < bins; ++g)
      if (sigma_s[g * cells + c] > 0.0) return true;
  }
  return false;
}

/// The region's index eta per bin and cell and its group index eta + nu d(eta)/d(nu)
/// (the derivative by central differences); both must be finite and positive.
static void apply_index(const RegionSpec& r, const mesh::StructuredGrid& grid,
                        const FrequencyBins& bins, double time, const CutCells& cut,
                        MaterialFields& m) {
  FieldEvaluator eval(*r.eta, time);
  for_region_cells(r, grid, cut, [&](std::size_t c, const glm::dvec3& p, double f) {
    for (std::size_t g = 0; g < m.bins; ++g) {
      const double nu = bins.center(g), e = eval(p, nu);
      // Group index eta + nu d(eta)/d(nu), the derivative by central differences.
      const double h = 1e-5 * nu, slope = (eval(p, nu + h) - eval(p, nu - h)) / (2.0 * h);
      const double ng = e + nu * slope;
      if (!(e > 0.0) || !std::isfinite(e) || !(ng > 0.0) || !std::isfinite(ng))
        throw MaterialError(r.eta->origin + ": index " + std::to_string(e) + " (group index " +
                            std::to_string(ng) + ") at (" + std::to_string(p.x) + ", " +
                            std::to_string(p.y) + ", " + std::to_string(p.z) +
                            "), nu = " + std::to_string(nu) + " must be finite and > 0");
      mix(m.eta[g * m.cells + c], e, f);
      // A constant or frequency-free expression has no dispersion: keep it exact.
      mix(m.group_index[g * m.cells + c], std::abs(slope) < 1e-9 * e ? e : ng, f);
    }
  });
}

static void add_thermal_emission(const Scene& scene, const FrequencyBins& bins,
                                 bool directional_absorption, MaterialFields& m) {
  // Thermal emission Q = sigma_a eta^2 B_bin(T), once the coefficients are final; with a
  // direction-dependent sigma_a it is emitted per direction (Kirchhoff's law).
  if (!m.thermal) return;
  const PhaseShape shape{m.bins, m.ordinates, m.cells};
  for (std::size_t c = 0; c < m.cells; ++c) {
    if (std::isnan(m.temperature[c])) continue;
    for (std::size_t g = 0; g < m.bins; ++g) {
      const double e2b =
          m.eta[g * m.cells + c] * m.eta[g * m.cells + c] *
          planck_bin(bins.edges[g], bins.edges[g + 1], m.temperature[c], scene.units);
      if (!directional_absorption) {
        m.source[g * m.cells + c] += m.sigma_a[g * m.cells + c] * e2b;
        continue;
      }
      for (std::size_t d = 0; d < m.ordinates; ++d) {
        const std::size_t i = shape.index(g, d, c);
        m.angular_source[i] += m.sigma_a_angular[i] * e2b;
      }
    }
  }
}

/// A cell's coefficient summed over bins.
static double bin_sum(const MaterialFields& m, const std::vector<double>& v, std::size_t c) {
  double sum = 0.0;
  for (std::size_t g = 0; g < m.bins; ++g) sum += v[g * m.cells + c];
  return sum;
}

static std::vector<double> bin_sums(const MaterialFields& m, const std::vector<double>& v) {
  std::vector<double> sums(m.cells);
  for (std::size_t c = 0; c < m.cells; ++c) sums[c] = bin_sum(m, v, c);
  return sums;
}

/// In a cell a region covers by f < 1: the weights of its part (f times its own
/// coefficient, from `now` and what lay `under` it) and of the rest.
static std::pair<double, double> part_weights(const MaterialFields& m,
                                              const std::vector<double>& under,
                                              const std::vector<double>& now, std::size_t c,
                                              double f) {
  const double mixed = bin_sum(m, now, c), own = (mixed - (1.0 - f) * under[c]) / f;
  return {f * std::max(own, 0.0), (1.0 - f) * under[c]};
}

/// The region's Henyey-Greenstein g; a cut cell's is the sigma_s-weighted mean of its
/// parts' (the mean cosine of what it scatters).
static void apply_phase(const RegionSpec& r, const mesh::StructuredGrid& grid, const CutCells& cut,
                        const std::vector<double>& scattering_under, MaterialFields& m) {
  for_region_cells(r, grid, cut, [&](std::size_t c, const glm::dvec3&, double f) {
    if (f == 1.0) {
      m.hg_g[c] = *r.henyey_greenstein_g;
      return;
    }
    const auto [own, rest] = part_weights(m, scattering_under, m.sigma_s, c, f);
    if (own + rest > 0.0)
      m.hg_g[c] = (own * *r.henyey_greenstein_g + rest * m.hg_g[c]) / (own + rest);
  });
}

/// The region's temperature. A cut cell emits sigma_a(mixed) B(T) with T^4 its parts'
/// sigma_a-weighted mean of T^4: the grey power sigma T^4 of its parts, exactly (no
/// temperature under the region counts as 0 K).
static void apply_temperature(const RegionSpec& r, const mesh::StructuredGrid& grid,
                              const FrequencyBins& bins, double time, const CutCells& cut,
                              const std::vector<double>& absorption_under, MaterialFields& m) {
  if (!m.thermal) m.temperature.assign(m.cells, std::nan(""));
  m.thermal = true;
  FieldEvaluator eval(*r.temperature, time);
  for_region_cells(r, grid, cut, [&](std::size_t c, const glm::dvec3& p, double f) {
    const double t = eval(p, bins.center(0));
    check_value(t, *r.temperature, p, bins.center(0), true);
    if (f == 1.0) {
      m.temperature[c] = t;
      return;
    }
    const double under = std::isnan(m.temperature[c]) ? 0.0 : m.temperature[c];
    const auto [own, rest] = part_weights(m, absorption_under, m.sigma_a, c, f);
    const double t4 = own + rest > 0.0
                          ? (own * std::pow(t, 4) + rest * std::pow(under, 4)) / (own + rest)
                          : f * std::pow(t, 4) + (1.0 - f) * std::pow(under, 4);
    m.temperature[c] = std::pow(t4, 0.25);
  });
}

MaterialFields evaluate_materials(const Scene& scene, const mesh::StructuredGrid& grid,
                                  const FrequencyBins& bins,
                                  const quadrature::ProductQuadrature& quadrature, double time) {
  MaterialFields m;
  m.cells = grid.cell_count();
  m.scattering_elsewhere = scene.scattering_elsewhere;
  m.graded_elsewhere = scene.graded_elsewhere;
  m.bins = bins.count();
  m.sigma_a.assign(m.cells * m.bins, 0.0);
  m.sigma_s.assign(m.cells * m.bins, 0.0);
  m.source.assign(m.cells * m.bins, 0.0);
  m.hg_g.assign(m.cells, 0.0);
  m.eta.assign(m.cells * m.bins, 1.0);
  m.group_index.assign(m.cells * m.bins, 1.0);
  const bool directional =
      std::any_of(scene.regions.begin(), scene.regions.end(),
                  [](const RegionSpec& r) { return r.source && r.source->directional; });
  if (directional) {
    m.ordinates = quadrature.size();
    m.angular_source.assign(m.bins * m.ordinates * m.cells, 0.0);
  }
  const bool directional_absorption =
      std::any_of(scene.regions.begin(), scene.regions.end(),
                  [](const RegionSpec& r) { return r.sigma_a && r.sigma_a->directional; });
  if (directional_absorption) {
    m.ordinates = quadrature.size();
    m.sigma_a_angular.assign(m.bins * m.ordinates * m.cells, 0.0);
    if (m.angular_source.empty()) m.angular_source.assign(m.bins * m.ordinates * m.cells, 0.0);
  }
  const bool directional_scattering =
      std::any_of(scene.regions.begin(), scene.regions.end(),
                  [](const RegionSpec& r) { return r.sigma_s && r.sigma_s->directional; });
  if (directional_scattering) {
    m.ordinates = quadrature.size();
    m.sigma_s_angular.assign(m.bins * m.ordinates * m.cells, 0.0);
  }
  const bool fractions = scene.volume_fractions;
  for (const RegionSpec& r : scene.regions) {
    const CutCells cut = cut_cells(r, grid, fractions);
    const std::vector<double> absorption_under =
        fractions && r.temperature ? bin_sums(m, m.sigma_a) : std::vector<double>{};
    const std::vector<double> scattering_under =
        fractions && r.henyey_greenstein_g ? bin_sums(m, m.sigma_s) : std::vector<double>{};
    if (r.sigma_s && directional_scattering)
      apply_per_direction(*r.sigma_s, r, grid, bins, quadrature, time, cut, m.sigma_s_angular,
                          m.sigma_s);
    if (r.sigma_a && directional_absorption) {
      apply_per_direction(*r.sigma_a, r, grid, bins, quadrature, time, cut, m.sigma_a_angular,
                          m.sigma_a);
    } else if (r.sigma_a) {
      // The isotropic value in every direction; in a cell covered in part, mixed with
      // the direction-dependent one under it as the mean is.
      std::vector<double> before;
      if (directional_absorption) before = m.sigma_a;
      apply(*r.sigma_a, r, grid, bins, {m.sigma_a, true, false}, time, cut);
      for (std::size_t gd = 0; gd < m.bins * m.ordinates && directional_absorption; ++gd) {
        const std::size_t g = gd / m.ordinates;
        for_region_cells(r, grid, cut, [&](std::size_t c, const glm::dvec3&, double f) {
          const std::size_t i = g * m.cells + c;
          const double own = f == 1.0 ? m.sigma_a[i] : (m.sigma_a[i] - (1.0 - f) * before[i]) / f;
          mix(m.sigma_a_angular[gd * m.cells + c], own, f);
        });
      }
    }
    if (r.sigma_s && !directional_scattering)
      apply(*r.sigma_s, r, grid, bins, {m.sigma_s, true, false}, time, cut);
    if (r.source && r.source->directional) {
      apply_directional(*r.source, r, grid, bins, quadrature, m, time, cut);
    } else if (r.source) {
      apply(*r.source, r, grid, bins, {m.source, false, true}, time, cut);
      if (directional)  // an isotropic region overrides an earlier directional one
        for_region_cells(r, grid, cut, [&](std::size_t c, const glm::dvec3&, double f) {
          for (std::size_t gd = 0; gd < m.bins * m.ordinates; ++gd)
            mix(m.angular_source[gd * m.cells + c], 0.0, f);
        });
    }
    if (r.henyey_greenstein_g) apply_phase(r, grid, cut, scattering_under, m);
    if (r.eta) apply_index(r, grid, bins, time, cut, m);
    if (r.temperature) apply_temperature(r, grid, bins, time, cut, absorption_under, m);
  }
  m.wall_eta = wall_index(scene, grid, bins, m.eta, time);
  add_thermal_emission(scene, bins, directional_absorption, m);
  return m;
}

struct PointIndex::Regions {
  // Last region first: the first that contains a point gives its index.
  std::vector<const RegionSpec*> regions;
  std::vector<std::unique_ptr<FieldEvaluator>> evaluators;
  double nu = 0.0;
};

PointIndex::PointIndex(const Scene& scene, double nu, double time)
    : regions_(std::make_unique<Regions>()), dimension_(scene.dimension) {
  regions_->nu = nu;
  double extent = 0.0;
  for (int a = 0; a < scene.dimension; ++a)
    extent = std::max(extent, scene.upper[static_cast<std::size_t>(a)] -
                                  scene.lower[static_cast<std::size_t>(a)]);
  step_ = kGradientStep * extent;
  std::optional<double> constant;
  bool covered = false;  // a constant region everywhere sets the index under the others
  for (auto r = scene.regions.rbegin(); r != scene.regions.rend(); ++r) {
    if (!r->eta) continue;
    regions_->regions.push_back(&*r);
    regions_->evaluators.push_back(std::make_unique<FieldEvaluator>(*r->eta, time));
    const bool is_constant = !r->eta->is_expression() && !r->eta->sampled;
    if (!is_constant || (constant && *constant != r->eta->constant)) uniform_ = false;
    constant = r->eta->constant;
    covered = covered || r->shape.kind == ShapeKind::everywhere;
  }
  // Regions of one constant other than 1 that leave some of the domain at the default 1.
  if (uniform_ && constant && *constant != 1.0 && !covered) uniform_ = false;
}

PointIndex::~PointIndex() = default;

double PointIndex::eta(const glm::dvec3& p) const {
  for (std::size_t n = 0; n < regions_->regions.size(); ++n)
    if (regions_->regions[n]->shape.contains(p, dimension_))
      return (*regions_->evaluators[n])(p, regions_->nu);
  return 1.0;
}

glm::dvec3 PointIndex::gradient(const glm::dvec3& p) const {
  glm::dvec3 g(0.0);
  if (uniform_) return g;
  const double here = eta(p);
  for (int a = 0; a < dimension_; ++a) {
    glm::dvec3 hi = p, lo = p;
    hi[a] += step_;
    lo[a] -= step_;
    const double forward = (eta(hi) - here) / step_, backward = (here - eta(lo)) / step_;
    // Central where both sides agree; next to a jump, the side that does not cross it.
    const bool smooth =
        std::abs(forward - backward) <= 0.5 * (std::abs(forward) + std::abs(backward)) + 1e-6;
    g[a] = smooth ? 0.5 * (forward + backward)
                  : (std::abs(forward) < std::abs(backward) ? forward : backward);
  }
  return g;
}

}  // namespace ordinate
