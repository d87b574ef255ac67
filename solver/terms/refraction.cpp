#include "solver/terms/refraction.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "solver/linear/graph_poisson.hpp"

namespace ordinate {
namespace {

/// A component vector in the quadrature's frame (mu measured from its polar axis).
std::array<double, 3> to_frame(const glm::dvec3& v, quadrature::PolarAxis axis) {
  return axis == quadrature::PolarAxis::z ? std::array<double, 3>{v.x, v.y, v.z}
                                          : std::array<double, 3>{v.y, v.z, v.x};
}

}  // namespace

Refraction::Refraction(const mesh::StructuredGrid& grid, const quadrature::ProductQuadrature& quad,
                       const std::vector<double>& eta,
                       const std::array<std::vector<double>, 6>& wall_eta, std::size_t bins,
                       AngularScheme scheme)
    : grid_(grid), quadrature_(quad) {
  const std::size_t nd = quad.size();
  // Direction faces with their exact flux integrals per unit component of g'.
  const int nm = quad.n_mu(), np = quad.n_phi();
  faces_of_.assign(nd, {});
  for (int a = 0; a < nm; ++a)
    for (int b = 0; b < np; ++b) {
      const std::size_t d = static_cast<std::size_t>(a * np + b);
      const quadrature::Ordinate& o = quad[d];
      // phi face at phi_hi toward (a, b+1): F = (cos phi g'_y - sin phi g'_x)(asin mu_hi - asin
      // mu_lo).
      const double span = std::asin(o.mu_hi) - std::asin(o.mu_lo);
      faces_.push_back({d,
                        static_cast<std::size_t>(a * np + (b + 1) % np),
                        {-std::sin(o.phi_hi) * span, std::cos(o.phi_hi) * span, 0.0}});
      if (a + 1 < nm) {
        // mu face at mu_hi toward (a+1, b): F = g'_z (1 - mu^2) dphi - mu s [g'_x dsin - g'_y
        // dcos].
        const double mu = o.mu_hi, s = std::sqrt(std::max(0.0, 1.0 - mu * mu));
        const double dsin = std::sin(o.phi_hi) - std::sin(o.phi_lo),
                     dcos = std::cos(o.phi_hi) - std::cos(o.phi_lo);
        faces_.push_back(
            {d,
             static_cast<std::size_t>((a + 1) * np + b),
             {-mu * s * dsin, mu * s * dcos, (1.0 - mu * mu) * (o.phi_hi - o.phi_lo)}});
      }
    }
  for (std::size_t f = 0; f < faces_.size(); ++f) {
    faces_of_[faces_[f].from].push_back(f);
    faces_of_[faces_[f].to].push_back(f);
  }

  // Conservative correction: for each component k, potentials p with
  // sum over faces (p_d - p_neighbour) = R_d = -2 w_d (w'_d,k - wbar'_d,k), where
  // wbar is what the exact integrals imply (their divergence is -2 w_d wbar . g').
  std::vector<std::vector<double>> potentials(3, std::vector<double>(nd, 0.0));
  for (int comp = 0; comp < 3; ++comp) {
    std::vector<double>& residual = potentials[static_cast<std::size_t>(comp)];
    for (std::size_t d = 0; d < nd; ++d) {
      double exact = 0.0;  // outward sum of the exact fluxes for g' = e_comp
      for (std::size_t f : faces_of_[d])
        exact += (faces_[f].from == d ? 1.0 : -1.0) * faces_[f].k[comp];
      residual[d] =
          -2.0 * quad[d].weight * to_frame(quad[d].omega, quad.polar_axis())[comp] - exact;
    }
    // The residual sums to zero by the quadrature's symmetry; remove its round-off.
    double mean = 0.0;
    for (double v : residual) mean += v;
    mean /= static_cast<double>(nd);
    for (double& v : residual) v -= mean;
  }
  // Graph Laplacian (L p)_d = sum_faces (p_d - p_nbr) = R_d, solved exactly.
  std::vector<std::pair<std::size_t, std::size_t>> edges;
  edges.reserve(faces_.size());
  for (const Face& f : faces_) edges.emplace_back(f.from, f.to);
  linear::solve_graph_poisson(nd, edges, potentials);
  for (int comp = 0; comp < 3; ++comp) {
    const std::vector<double>& p = potentials[static_cast<std::size_t>(comp)];
    for (Face& f : faces_) f.k[comp] += p[f.from] - p[f.to];
  }

  if (scheme == AngularScheme::second_order) reconstruction_.emplace(quad, face_fluxes());
  const auto [lo, hi] = std::minmax_element(eta.begin(), eta.end());
  reason_ = "eta varies in space (" + std::to_string(*lo) + " to " + std::to_string(*hi) +
            "): angular redistribution, well balanced in L / eta^2, solved upwind in each cell, " +
            (reconstruction_ ? "second order in angle (limited reconstruction)"
                             : "first order in angle (upwind)");
  fields_.resize(bins);
  for (std::size_t g = 0; g < bins; ++g)
    build_field(fields_[g], eta.data() + g * grid.cell_count(), wall_eta, g);
}

void Refraction::build_field(IndexField& field, const double* eta,
                             const std::array<std::vector<double>, 6>& wall_eta, std::size_t bin) {
  const std::size_t nc = grid_.cell_count();
  const auto n = grid_.cell_counts();
  field.eta2.resize(nc);
  for (std::size_t c = 0; c < nc; ++c) field.eta2[c] = eta[c] * eta[c];
  // eta^2 on faces: the mean of the two cells; a boundary face takes the wall's own
  // (the index at the wall, as the wall's emission and inflow see it).
  for (int a = 0; a < 3; ++a) {
    std::array<std::size_t, 3> m = n;
    m[a] += 1;
    field.eta2_face[a].assign(m[0] * m[1] * m[2], 1.0);
    for (std::size_t k = 0; k < m[2]; ++k)
      for (std::size_t j = 0; j < m[1]; ++j)
        for (std::size_t i = 0; i < m[0]; ++i) {
          std::size_t lo[3] = {i, j, k}, hi[3] = {i, j, k};
          const std::size_t f = (k * m[1] + j) * m[0] + i;
          const std::size_t idx[3] = {i, j, k};
          const bool first = idx[a] == 0, last = idx[a] == n[a];
          if (!first) lo[a] -= 1;
          if (last) hi[a] -= 1;
          const double e_lo = field.eta2[grid_.index(lo[0], lo[1], lo[2])],
                       e_hi = field.eta2[grid_.index(hi[0], hi[1], hi[2])];
          field.eta2_face[a][f] = first ? e_hi : last ? e_lo : 0.5 * (e_lo + e_hi);
          if ((first || last) && a < grid_.dimension()) {
            const std::vector<double>& w =
                wall_eta[static_cast<std::size_t>(2 * a + (last ? 1 : 0))];
            // Face cells in the sweep's order: x faces [k][j], y faces [k][i], z faces [j][i].
            const std::size_t cell = a == 0 ? k * n[1] + j : a == 1 ? k * n[0] + i : j * n[0] + i;
            const double e = w[bin * (nc / n[a]) + cell];
            field.eta2_face[a][f] = e * e;
          }
        }
  }
  // g = D(eta^2) / (2 eta^2) per cell, from the same face values.
  field.g_frame.resize(3 * nc);
  for (std::size_t k = 0; k < n[2]; ++k)
    for (std::size_t j = 0; j < n[1]; ++j)
      for (std::size_t i = 0; i < n[0]; ++i) {
        const std::size_t c = grid_.index(i, j, k);
        glm::dvec3 g(0.0);
        const std::size_t fx = (k * n[1] + j) * (n[0] + 1) + i,
                          fy = (k * (n[1] + 1) + j) * n[0] + i, fz = (k * n[1] + j) * n[0] + i;
        g.x = (field.eta2_face[0][fx + 1] - field.eta2_face[0][fx]) / grid_.spacing(0);
        if (grid_.dimension() >= 2)
          g.y = (field.eta2_face[1][fy + n[0]] - field.eta2_face[1][fy]) / grid_.spacing(1);
        if (grid_.dimension() >= 3)
          g.z = (field.eta2_face[2][fz + n[0] * n[1]] - field.eta2_face[2][fz]) / grid_.spacing(2);
        const auto frame = to_frame(g / (2.0 * field.eta2[c]), quadrature_.polar_axis());
        for (int a = 0; a < 3; ++a) field.g_frame[3 * c + a] = frame[a];
      }
}

double Refraction::flux(const IndexField& field, const Face& f, std::size_t c) const {
  const double* g = field.g_frame.data() + 3 * c;
  return f.k[0] * g[0] + f.k[1] * g[1] + f.k[2] * g[2];
}

Refraction::BatchCoupling Refraction::couple_within(const std::vector<std::size_t>& lanes) const {
  BatchCoupling out;
  std::vector<int> lane_of(quadrature_.size(), -1);
  for (std::size_t l = 0; l < lanes.size(); ++l) lane_of[lanes[l]] = static_cast<int>(l);
  // [face slot][lane], the slot a face has among the receiving lane's faces (as
  // outflow_k's): a face and its value ratio mu then sit at the same index in the rates
  // and in RefractiveBatch::face_ratio. A slot without a face inside the batch (none
  // there, at a pole, or one crossing to another batch) brings nothing: the lane itself,
  // k = 0, so that the ordered solve's sums have a fixed trip count.
  const std::size_t L = lanes.size(), slots = static_cast<std::size_t>(sweep::kOutflowFaces);
  out.from.assign(slots * L, 0);
  for (auto& k : out.k) k.assign(slots * L, 0.0);
  for (std::size_t l = 0; l < L; ++l) {
    const std::size_t to = lanes[l];
    if (faces_of_[to].size() > slots)
      throw std::logic_error("an ordinate with more direction faces than the sweep's slots");
    for (std::size_t s = 0; s < slots; ++s) {
      out.from[s * L + l] = static_cast<int>(l);
      if (s >= faces_of_[to].size()) continue;
      const Face& f = faces_[faces_of_[to][s]];
      const std::size_t other = f.to == to ? f.from : f.to;
      if (lane_of[other] < 0) continue;
      // Signed toward `to` and per unit solid angle of it (1 / w > 0 keeps max's sign).
      const double scale = (f.to == to ? 1.0 : -1.0) / quadrature_[to].weight;
      out.from[s * L + l] = lane_of[other];
      for (int a = 0; a < 3; ++a) out.k[static_cast<std::size_t>(a)][s * L + l] = scale * f.k[a];
    }
    const auto w = to_frame(quadrature_[to].omega, quadrature_.polar_axis());
    out.direction.insert(out.direction.end(), w.begin(), w.end());
  }
  // The outflow removal of the sweep (the flux leaving `d` through each face, positive
  // from -> to), recomputed per cell from g: it costs a few lane-wide multiplies, where a
  // stored rate per ordinate and cell would cost as much memory as psi and its traffic.
  for (auto& k : out.outflow_k) k.assign(static_cast<std::size_t>(sweep::kOutflowFaces) * L, 0.0);
  for (std::size_t l = 0; l < L; ++l) {
    const std::size_t d = lanes[l];
    if (faces_of_[d].size() > static_cast<std::size_t>(sweep::kOutflowFaces))
      throw std::logic_error(
          "an ordinate with more direction faces than the sweep's outflow slots");
    for (std::size_t s = 0; s < faces_of_[d].size(); ++s) {
      const Face& f = faces_[faces_of_[d][s]];
      const double scale = (f.from == d ? 1.0 : -1.0) / quadrature_[d].weight;
      for (int a = 0; a < 3; ++a)
        out.outflow_k[static_cast<std::size_t>(a)][s * L + l] = scale * f.k[a];
    }
  }
  return out;
}

void Refraction::describe(std::size_t bin, sweep::RefractiveBatch& batch) const {
  const IndexField& f = fields_[bin];
  batch.eta2_cell = f.eta2.data();
  for (int a = 0; a < 3; ++a) batch.eta2_face[a] = f.eta2_face[a].data();
  batch.gradient = f.g_frame.data();
}

Refraction::BatchCrossing Refraction::cross_into(const std::vector<std::size_t>& lanes,
                                                 const std::vector<int>& batch_of) const {
  BatchCrossing out;
  for (std::size_t l = 0; l < lanes.size(); ++l) {
    const std::size_t to = lanes[l];
    for (std::size_t fi : faces_of_[to]) {
      const Face& f = faces_[fi];
      const std::size_t other = f.to == to ? f.from : f.to;
      if (batch_of[other] == batch_of[to]) continue;
      out.face.push_back(fi);
      out.lane.push_back(l);
      out.from.push_back(other);
      // Flux toward `to` is positive F on a face it receives (to == f.to), negative else.
      out.sign.push_back(f.to == to ? 1.0 : -1.0);
      out.sender_slot.push_back(slot_of(other, fi));
      out.inv_w.push_back(1.0 / quadrature_[to].weight);
    }
  }
  return out;
}

void Refraction::batch_inflow(std::size_t bin, const double* L, const BatchCrossing& crossing,
                              std::size_t stride, double* out, const double* const* ratio,
                              const std::size_t* ratio_stride) const {
  const IndexField& field = fields_[bin];
  const std::size_t nc = grid_.cell_count(), n = crossing.face.size();
  for (std::size_t c = 0; c < nc; ++c) {
    double* row = out + c * stride;
    for (std::size_t e = 0; e < n; ++e) {
      const double toward = crossing.sign[e] * flux(field, faces_[crossing.face[e]], c);
      if (toward > 0.0)
        row[crossing.lane[e]] += toward * crossing.inv_w[e] * L[crossing.from[e] * nc + c] *
                                 (ratio ? ratio[e][c * ratio_stride[e]] : 1.0);
    }
  }
}

std::vector<AngularReconstruction::FaceFlux> Refraction::face_fluxes() const {
  std::vector<AngularReconstruction::FaceFlux> fluxes;
  fluxes.reserve(faces_.size());
  for (const Face& f : faces_) fluxes.push_back({f.from, f.to, f.k});
  return fluxes;
}

std::size_t Refraction::slot_of(std::size_t d, std::size_t face) const {
  const auto& faces = faces_of_[d];
  return static_cast<std::size_t>(std::find(faces.begin(), faces.end(), face) - faces.begin());
}

bool Refraction::couples(const std::vector<int>& batch_of, int a, int b) const {
  return std::any_of(faces_.begin(), faces_.end(), [&](const Face& f) {
    const int x = batch_of[f.from], y = batch_of[f.to];
    return (x == a && y == b) || (x == b && y == a);
  });
}

double Refraction::conservation_defect() const {
  const std::size_t nc = grid_.cell_count();
  double worst = 0.0;
  for (const IndexField& field : fields_)
    for (std::size_t c = 0; c < nc; ++c) {
      double net = 0.0, scale = 0.0;  // sum_d w_d (removal - inflow) for L = 1
      for (std::size_t d = 0; d < quadrature_.size(); ++d)  // the removal as the sweep has it
        for (std::size_t fi : faces_of_[d]) {
          const Face& f = faces_[fi];
          const double outward = (f.from == d ? 1.0 : -1.0) / quadrature_[d].weight;
          const double* g = field.g_frame.data() + 3 * c;
          net +=
              quadrature_[d].weight *
              std::max(outward * f.k[0] * g[0] + outward * f.k[1] * g[1] + outward * f.k[2] * g[2],
                       0.0);
        }
      for (const Face& f : faces_) {
        const double F = std::abs(flux(field, f, c));
        net -= F;
        scale += F;
      }
      worst = std::max(worst, scale > 0.0 ? std::abs(net) / scale : 0.0);
    }
  return worst;
}

}  // namespace ordinate
