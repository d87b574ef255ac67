#include "solver/problem/boundary_conditions.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <limits>
#include <numbers>

#include "solver/problem/field_evaluator.hpp"
#include "solver/problem/planck.hpp"

namespace ordinate {

std::size_t BoundaryConditions::face_cells(const mesh::StructuredGrid& grid, int axis) {
  return grid.cell_count() / grid.cells(axis);
}

std::vector<glm::dvec3> BoundaryConditions::face_cell_centres(const mesh::StructuredGrid& grid,
                                                              int face) {
  const int axis = face / 2, u = axis == 0 ? 1 : 0, v = axis == 2 ? 1 : 2;
  const auto n = grid.cell_counts();
  const double plane = face % 2 ? grid.upper(axis) : grid.lower(axis);
  std::vector<glm::dvec3> centres;
  centres.reserve(face_cells(grid, axis));
  for (std::size_t b = 0; b < n[static_cast<std::size_t>(v)]; ++b)
    for (std::size_t a = 0; a < n[static_cast<std::size_t>(u)]; ++a) {
      std::size_t ijk[3] = {0, 0, 0};
      ijk[u] = a, ijk[v] = b;
      glm::dvec3 p = grid.cell_center(ijk[0], ijk[1], ijk[2]);
      p[axis] = plane;
      centres.push_back(p);
    }
  return centres;
}

BoundaryConditions::BoundaryConditions(const Scene& scene, const mesh::StructuredGrid& grid,
                                       const quadrature::ProductQuadrature& quadrature,
                                       const FrequencyBins& bins,
                                       const std::array<std::vector<double>, 6>& wall_eta,
                                       double time)
    : specs_(scene.boundaries),
      quadrature_(quadrature),
      ordinates_(quadrature.size()),
      dimension_(grid.dimension()) {
  const int dim = grid.dimension();
  for (int f = 0; f < 6; ++f) {
    face_cells_[f] = face_cells(grid, f / 2);
  }
  for (std::size_t g = 0; g < bins.count(); ++g) bin_width_.push_back(bins.width(g));
  for (int f = 0; f < 6; ++f)
    for (std::size_t g = 0; g < bins.count(); ++g)
      isotropic_[f].push_back(specs_[f].temperature
                                  ? specs_[f].emissivity_of(g) *
                                        planck_bin(bins.edges[g], bins.edges[g + 1],
                                                   *specs_[f].temperature, scene.units)
                                  : specs_[f].radiance * bins.width(g));
  for (int f = 0; f < 2 * dim; ++f)
    if (specs_[f].varying) evaluate_along_face(f, scene, grid, bins, time);
  for (int f = 0; f < 2 * dim; ++f) {
    const int axis = f / 2;
    const double inward = f % 2 == 0 ? 1.0 : -1.0;
    for (std::size_t d = 0; d < ordinates_; ++d)
      if (inward * quadrature[d].omega[axis] > 0.0)
        half_range_[f] += quadrature[d].weight * std::abs(quadrature[d].omega[axis]);
    if (scene.exact_inflow_flux && specs_[f].kind == FaceKind::isotropic)
      inflow_scale_[f] = std::numbers::pi / half_range_[f];
  }

  // Black walls in contact with a medium of index eta_w emit eta_w^2 B (face cells in the
  // kernel's order: x faces [k][j], y faces [k][i], z faces [j][i]).
  for (int f = 0; f < 2 * dim; ++f) {
    const std::vector<double>& w = wall_eta[static_cast<std::size_t>(f)];
    if (!specs_[f].temperature ||
        std::all_of(w.begin(), w.end(), [](double e) { return e == 1.0; }))
      continue;
    for (double e : w) wall_eta2_[f].push_back(e * e);
  }

  // Outflow storage only where a condition reads it.
  for (int f = 0; f < 2 * dim; ++f) {
    const FaceKind k = specs_[f].kind;
    const bool grey = k == FaceKind::isotropic && specs_[f].grey();
    if (k == FaceKind::reflective || k == FaceKind::periodic || grey) {
      const int stored_face = k == FaceKind::periodic ? (f ^ 1) : f;
      stored_[stored_face].assign(bins.count() * ordinates_ * face_cells_[stored_face], 0.0);
    }
    if (grey) {
      for (std::size_t g = 0; g < bins.count(); ++g)
        reflectivity_[f].push_back(1.0 - specs_[f].emissivity_of(g));
      reflected_[f].assign(bins.count() * face_cells_[f], 0.0);
    }
  }

  // Beams carry the flux F dnu on the ordinates nearest the beam direction (see
  // beam_ordinates in the header): their net flux points the way asked, within the
  // resolved plane (or line), as a beam of a 2D (1D) scene must.
  for (int f = 0; f < 2 * dim; ++f)
    if (specs_[f].kind == FaceKind::beam) build_beam(f, grid);
  build_sweep_order(scene);
}

bool BoundaryConditions::time_dependent(const Scene& scene) {
  return std::any_of(scene.boundaries.begin(), scene.boundaries.end(),
                     [](const BoundarySpec& b) { return b.varying && b.varying->time_dependent; });
}

void BoundaryConditions::evaluate_along_face(int f, const Scene& scene,
                                             const mesh::StructuredGrid& grid,
                                             const FrequencyBins& bins, double time) {
  const BoundarySpec& s = specs_[f];
  FieldEvaluator eval(*s.varying, time);
  const std::vector<glm::dvec3> centres = face_cell_centres(grid, f);
  std::vector<double>& out = along_face_[f];
  out.assign(bins.count() * face_cells_[f], 0.0);
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const glm::dvec3& p = centres[i];
    for (std::size_t g = 0; g < bins.count(); ++g) {
      const double value = eval(p, bins.center(g));
      if (!std::isfinite(value) || value < 0.0)
        throw MaterialError(s.varying->origin + ": value " + std::to_string(value) + " at (" +
                            std::to_string(p.x) + ", " + std::to_string(p.y) + ", " +
                            std::to_string(p.z) + ")" +
                            (s.varying->time_dependent ? ", t = " + std::to_string(time) : "") +
                            " must be finite and >= 0");
      // A temperature gives e B over the bin; a radiance or a beam's flux its value dnu.
      out[g * face_cells_[f] + i] =
          s.temperature ? s.emissivity_of(g) *
                              planck_bin(bins.edges[g], bins.edges[g + 1], value, scene.units)
                        : value * bins.width(g);
    }
  }
}

void BoundaryConditions::build_beam(int f, const mesh::StructuredGrid& grid) {
  const int dim = grid.dimension();
  const auto n = grid.cell_counts();
  const quadrature::ProductQuadrature& quadrature = quadrature_;
  const int axis = f / 2;
  const double inward = f % 2 == 0 ? 1.0 : -1.0;
  // Nearest: the largest cosine to the beam; in 1D the closest normal cosine, the only
  // part of a direction a slab resolves (the azimuths come in as mirror images below).
  double best = -std::numeric_limits<double>::infinity();
  std::size_t nearest = 0;
  const glm::dvec3 unit = glm::normalize(specs_[f].direction);
  for (std::size_t d = 0; d < ordinates_; ++d) {
    const glm::dvec3& w = quadrature[d].omega;
    if (inward * w[axis] <= 0.0) continue;
    const double closeness = dim == 1 ? -std::abs(w[axis] - unit[axis]) : glm::dot(w, unit);
    if (closeness > best) best = closeness, nearest = d;
  }
  // Flux shares: in 2D split between the azimuthal neighbours of the nearest polar
  // level that bracket the beam, so that sum_d share_d omega_d / |omega_d,n| (the
  // direction of the net flux) has no component across the asked direction.
  std::vector<std::pair<std::size_t, double>> shares{{nearest, 1.0}};
  const glm::dvec3 asked = specs_[f].direction;
  if (dim == 2) {
    const glm::dvec3 t = glm::normalize(glm::dvec3(asked.x, asked.y, 0.0));
    const glm::dvec3 across(-t.y, t.x, 0.0);
    auto lateral = [&](std::size_t d) {  // the in-plane component across t of omega / |omega_n|
      const glm::dvec3& w = quadrature[d].omega;
      return glm::dot(w, across) / std::abs(w[axis]);
    };
    std::size_t below = ordinates_, above = ordinates_;
    for (std::size_t d = 0; d < ordinates_; ++d) {
      const glm::dvec3& w = quadrature[d].omega;
      if (inward * w[axis] <= 0.0 || quadrature[d].mu != quadrature[nearest].mu ||
          glm::dot(w, t) <= 0.0)
        continue;
      const double a = glm::dot(w, across);
      if (a <= 0.0 && (below == ordinates_ || a > glm::dot(quadrature[below].omega, across)))
        below = d;
      if (a >= 0.0 && (above == ordinates_ || a < glm::dot(quadrature[above].omega, across)))
        above = d;
    }
    if (below != ordinates_ && above != ordinates_ && below != above) {
      const double lb = lateral(below), la = lateral(above);
      const double share_below = la / (la - lb);
      shares = {{below, share_below}, {above, 1.0 - share_below}};
    }
  }
  std::vector<std::size_t>& carriers = beam_ordinates_[f];
  beam_radiance_[f].assign(ordinates_, 0.0);
  for (const auto& [d0, share] : shares) {
    std::vector<std::size_t> images{d0};
    for (int unresolved = dim; unresolved < 3; ++unresolved)
      for (std::size_t i = 0, n_before = images.size(); i < n_before; ++i) {
        const std::size_t mirror = quadrature.reflected(unresolved, images[i]);
        if (std::find(images.begin(), images.end(), mirror) == images.end())
          images.push_back(mirror);
      }
    // Mirror images share the weight and the face-normal cosine: equal radiances.
    for (std::size_t d : images) {
      const quadrature::Ordinate& o = quadrature[d];
      const double flux = specs_[f].varying ? 1.0 : specs_[f].normal_flux;  // along_face_ scales
      beam_radiance_[f][d] =
          share / static_cast<double>(images.size()) * flux / (o.weight * std::abs(o.omega[axis]));
      carriers.push_back(d);
    }
  }
  if (specs_[f].window) {  // face cells whose centres lie in the window (other axes)
    const auto& [lo, hi] = *specs_[f].window;
    for (std::size_t k = 0; k < n[2]; ++k)
      for (std::size_t j = 0; j < n[1]; ++j)
        for (std::size_t i = 0; i < n[0]; ++i) {
          const std::size_t ijk[3] = {i, j, k};
          if (ijk[axis] != (f % 2 ? n[axis] - 1 : 0)) continue;
          const glm::dvec3 p = grid.cell_center(i, j, k);
          bool inside = true;
          for (int a = 0; a < dim; ++a)
            if (a != axis) inside = inside && p[a] >= lo[a] && p[a] <= hi[a];
          beam_lit_[f].push_back(inside ? 1 : 0);
        }
  }
}

void BoundaryConditions::build_sweep_order(const Scene& scene) {
  const int dim = dimension_;
  const quadrature::ProductQuadrature& quadrature = quadrature_;
  // Sweep order: the sign pattern of an ordinate over the active axes, with each axis's
  // "first" sign the one travelling toward a face reflective on one side only.
  std::array<double, 3> first_sign{1.0, 1.0, 1.0};
  for (int axis = 0; axis < dim; ++axis) {
    const bool lo = specs_[2 * axis].kind == FaceKind::reflective,
               hi = specs_[2 * axis + 1].kind == FaceKind::reflective;
    const bool periodic = specs_[2 * axis].kind == FaceKind::periodic;
    if (lo && !hi) first_sign[axis] = -1.0;
    if (lo && hi) lagged_ = true, lag_reason_ = "reflective faces on both sides of an axis";
    if (periodic) lagged_ = true, lag_reason_ = "periodic faces";
    for (int f = 2 * axis; f < 2 * axis + 2; ++f)
      if (specs_[f].kind == FaceKind::isotropic && specs_[f].grey())
        lagged_ = true, lag_reason_ = "grey walls reflecting diffusely";
    for (int f = 2 * axis; f < 2 * axis + 2; ++f)
      if (specs_[f].kind != FaceKind::reflective && specs_[f].kind != FaceKind::periodic)
        closed_ = false;
  }
  // A block's solve must take the whole domain's path (whether it iterates, whether the
  // domain is closed) on every rank.
  if (scene.domain_faces) {
    lag_reason_ = scene.domain_faces->lag_reason;
    lagged_ = !lag_reason_.empty();
    closed_ = scene.domain_faces->closed;
  }
  groups_.assign(std::size_t{1} << dim, {});
  for (std::size_t d = 0; d < ordinates_; ++d) {
    std::size_t key = 0;
    for (int axis = 0; axis < dim; ++axis)
      if (quadrature[d].omega[axis] * first_sign[axis] < 0.0) key |= std::size_t{1} << axis;
    groups_[key].push_back(d);
  }
  // Stages: a group whose ordinates travel away from a reflective face reads the
  // outflow of its partners (one sign flipped along that axis), so it runs in a later
  // stage than they; groups of one stage are independent. Stage = how many reflective
  // axes the group travels away from the first sign along.
  std::size_t reflective_axes = 0;
  for (int axis = 0; axis < dim; ++axis)
    if (specs_[2 * axis].kind == FaceKind::reflective ||
        specs_[2 * axis + 1].kind == FaceKind::reflective)
      reflective_axes |= std::size_t{1} << axis;
  stages_.assign(static_cast<std::size_t>(std::popcount(reflective_axes)) + 1, {});
  for (std::size_t key = 0; key < groups_.size(); ++key)
    stages_[static_cast<std::size_t>(std::popcount(key & reflective_axes))].push_back(key);
}

std::size_t BoundaryConditions::state_size() const {
  std::size_t n = 0;
  for (const auto& s : stored_) n += s.size();
  return n;
}
void BoundaryConditions::save_state(double* out) const {
  for (const auto& s : stored_) out = std::copy(s.begin(), s.end(), out);
}
void BoundaryConditions::load_state(const double* in) {
  for (auto& s : stored_) {
    std::copy(in, in + s.size(), s.begin());
    in += s.size();
  }
}

bool BoundaryConditions::any_grey() const {
  for (int f = 0; f < 6; ++f)
    if (grey(f)) return true;
  return false;
}

double BoundaryConditions::half_range_outflow(int face, std::size_t bin, std::size_t cell) const {
  const int axis = face / 2;
  const double outward = face % 2 == 0 ? -1.0 : 1.0;
  const std::size_t n = face_cells_[face];
  double j = 0.0;
  for (std::size_t d = 0; d < ordinates_; ++d) {
    const double w_n = outward * quadrature_[d].omega[axis];
    if (w_n > 0.0)
      j += quadrature_[d].weight * w_n * stored_[face][stored_index(bin, d) * n + cell];
  }
  return j;
}

void BoundaryConditions::begin_pass() {
  for (int f = 0; f < 6; ++f) {
    if (!grey(f)) continue;
    const std::size_t n = face_cells_[f], bins = reflectivity_[f].size();
    const double per_ordinate = 1.0 / half_range_[f];
    for (std::size_t g = 0; g < bins; ++g)
      for (std::size_t i = 0; i < n; ++i)
        reflected_[f][g * n + i] = reflectivity_[f][g] * half_range_outflow(f, g, i) * per_ordinate;
  }
}

double BoundaryConditions::wall_radiance(int face, std::size_t bin, std::size_t cell) const {
  double l = along_face_[face].empty() ? isotropic_[face][bin]
                                       : along_face_[face][bin * face_cells_[face] + cell];
  if (!wall_eta2_[face].empty()) l *= wall_eta2_[face][bin * face_cells_[face] + cell];
  return l;
}

void BoundaryConditions::inflow(int face, std::size_t bin, std::size_t d, std::span<double> values,
                                bool homogeneous) const {
  const BoundarySpec& s = specs_[face];
  const bool emission_off = homogeneous || (walls_traced_ && s.kind == FaceKind::isotropic);
  if ((homogeneous && s.kind == FaceKind::beam) || (beams_traced_ && s.kind == FaceKind::beam) ||
      (emission_off && s.kind == FaceKind::isotropic && !grey(face))) {
    std::fill(values.begin(), values.end(), 0.0);
    return;
  }
  switch (s.kind) {
    case FaceKind::vacuum:
      std::fill(values.begin(), values.end(), 0.0);
      return;
    case FaceKind::isotropic: {
      // e eta_w^2 L pi / Q (emission), plus (1 - e) J / Q (a grey wall's reflection).
      const double emitted = emission_off ? 0.0 : isotropic_[face][bin] * inflow_scale_[face];
      std::fill(values.begin(), values.end(), emitted);
      if (!along_face_[face].empty() && !emission_off)
        for (std::size_t i = 0; i < values.size(); ++i)
          values[i] = along_face_[face][bin * values.size() + i] * inflow_scale_[face];
      if (!wall_eta2_[face].empty() && !emission_off)
        for (std::size_t i = 0; i < values.size(); ++i)
          values[i] *= wall_eta2_[face][bin * values.size() + i];
      if (grey(face))
        for (std::size_t i = 0; i < values.size(); ++i)
          values[i] += reflected_[face][bin * values.size() + i];
      return;
    }
    case FaceKind::beam:
      std::fill(values.begin(), values.end(), beam_radiance_[face][d] * bin_width_[bin]);
      if (!along_face_[face].empty())  // F dnu per cell in place of the uniform flux dnu
        for (std::size_t i = 0; i < values.size(); ++i)
          values[i] = beam_radiance_[face][d] * along_face_[face][bin * values.size() + i];
      if (!beam_lit_[face].empty())
        for (std::size_t i = 0; i < values.size(); ++i) values[i] *= beam_lit_[face][i];
      return;
    case FaceKind::reflective: {
      const std::size_t partner = quadrature_.reflected(face / 2, d);
      const double* src = stored_[face].data() + stored_index(bin, partner) * face_cells_[face];
      std::copy(src, src + values.size(), values.begin());
      return;
    }
    case FaceKind::periodic: {
      const int other = face ^ 1;
      const double* src = stored_[other].data() + stored_index(bin, d) * face_cells_[other];
      std::copy(src, src + values.size(), values.begin());
      return;
    }
  }
}

double BoundaryConditions::record_outflow(int face, std::size_t bin, std::size_t d,
                                          std::span<const double> values) {
  if (stored_[face].empty()) return 0.0;
  double* dst = stored_[face].data() + stored_index(bin, d) * face_cells_[face];
  double change = 0.0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    change = std::max(change, std::abs(values[i] - dst[i]));
    dst[i] = values[i];
  }
  return change;
}

std::vector<std::string> BoundaryConditions::beam_warnings() const {
  std::vector<std::string> out;
  if (beams_traced_) return out;
  constexpr double kDegree = std::numbers::pi / 180.0;
  for (int f = 0; f < 2 * dimension_; ++f) {
    if (beam_ordinates_[f].empty()) continue;
    // The angle in the resolved space (mirror images share it): the plane in 2D, the
    // slab cosine's polar angle in 1D, the full direction in 3D.
    glm::dvec3 asked = glm::normalize(specs_[f].direction);
    for (int a = dimension_; a < 3; ++a) asked[a] = 0.0;
    double widest = 0.0, largest = 0.0;
    for (std::size_t d : beam_ordinates_[f]) largest = std::max(largest, beam_radiance_[f][d]);
    for (std::size_t d : beam_ordinates_[f]) {
      if (beam_radiance_[f][d] <= 1e-9 * largest) continue;  // a share of nothing: on a node
      glm::dvec3 w = quadrature_[d].omega;
      double angle;
      if (dimension_ == 1) {
        angle = std::abs(std::acos(std::clamp(w.x, -1.0, 1.0)) -
                         std::acos(std::clamp(
                             specs_[f].direction.x / glm::length(specs_[f].direction), -1.0, 1.0)));
      } else {
        for (int a = dimension_; a < 3; ++a) w[a] = 0.0;
        angle =
            std::acos(std::clamp(glm::dot(glm::normalize(w), glm::normalize(asked)), -1.0, 1.0));
      }
      widest = std::max(widest, angle);
    }
    if (widest <= 3.0 * kDegree) continue;
    const std::string remedy =
        dimension_ == 2   ? "n_phi = 180 (azimuth cells 2 degrees wide) keeps any beam's within 2 "
                            "degrees, or solver.first_collision = \"auto\" traces it exactly"
        : dimension_ == 3 ? "solver.first_collision = \"auto\" traces it exactly"
                          : "a finer angles.n_mu brings the nearest slab cosine closer";
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "beam on %s: its ordinates lie up to %.1f degrees from its direction, so it "
                  "travels as beams that far apart; %s",
                  kFaceNames[static_cast<std::size_t>(f)], widest / kDegree, remedy.c_str());
    out.emplace_back(buf);
  }
  return out;
}

std::vector<std::string> BoundaryConditions::describe_beams() const {
  std::vector<std::string> out;
  for (int f = 0; f < 6; ++f) {
    if (beam_ordinates_[f].empty()) continue;
    if (beams_traced_) {
      const glm::dvec3 d = glm::normalize(specs_[f].direction);
      char buf[200];
      std::snprintf(
          buf, sizeof buf,
          "beam on %s: traced exactly along (%.4f, %.4f, %.4f) by the first-collision source; its "
          "scattered photons go to the ordinates",
          kFaceNames[static_cast<std::size_t>(f)], d.x, d.y, d.z);
      out.emplace_back(buf);
      continue;
    }
    glm::dvec3 net(0.0);
    std::string list;
    for (std::size_t d : beam_ordinates_[f]) {  // the net flux: sum_d w_d psi_d omega_d
      const quadrature::Ordinate& o = quadrature_[d];
      net += o.weight * beam_radiance_[f][d] * o.omega;
      char buf[96];
      std::snprintf(buf, sizeof buf, "%s%zu (mu %.4f, phi %.4f)", list.empty() ? "" : ", ", d, o.mu,
                    o.phi);
      list += buf;
    }
    // Compared where the grid resolves directions: in 1D and 2D the unresolved
    // components of the asked direction cannot be represented, and the mirror images
    // cancel them in the net flux by design.
    glm::dvec3 asked = specs_[f].direction, resolved_net = net;
    for (int a = dimension_; a < 3; ++a) asked[a] = 0.0, resolved_net[a] = 0.0;
    const double cosine =
        glm::dot(resolved_net, asked) / (glm::length(resolved_net) * glm::length(asked));
    const int axis = f / 2;
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "beam on %s: ordinate%s %s; net direction (%.4f, %.4f, %.4f), %.2f deg from the "
                  "direction asked "
                  "for in the resolved %dD space; normal cosine %.4f (asked %.4f)",
                  kFaceNames[static_cast<std::size_t>(f)], beam_ordinates_[f].size() > 1 ? "s" : "",
                  list.c_str(), net.x / glm::length(net), net.y / glm::length(net),
                  net.z / glm::length(net),
                  std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / std::numbers::pi, dimension_,
                  std::abs(quadrature_[beam_ordinates_[f].front()].omega[axis]),
                  std::abs(specs_[f].direction[axis]) / glm::length(specs_[f].direction));
    out.emplace_back(buf);
  }
  return out;
}

}  // namespace ordinate
