#include "solver/terms/angular_reconstruction.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace ordinate {

AngularReconstruction::AngularReconstruction(const quadrature::ProductQuadrature& quad,
                                             const std::vector<FaceFlux>& faces)
    : ordinates_(quad.size()) {
  const int nm = quad.n_mu(), np = quad.n_phi();
  const auto at = [np](int a, int b) {
    return static_cast<std::size_t>(a * np + (b % np + np) % np);
  };
  const auto latitude = [&](int a) { return std::asin(quad[at(a, 0)].mu); };
  const double half_pi = 0.5 * std::numbers::pi;
  faces_.reserve(faces.size());
  for (const FaceFlux& f : faces) {
    const int a_from = static_cast<int>(f.from) / np, b_from = static_cast<int>(f.from) % np;
    const int a_to = static_cast<int>(f.to) / np, b_to = static_cast<int>(f.to) % np;
    Face face{f.k, {}, {}};
    if (a_from == a_to) {
      // phi face at phi_hi of `from` (toward b + 1, periodic): uniform cells.
      const double dphi = quad[f.from].phi_hi - quad[f.from].phi_lo;
      const double dx_from = quad[f.from].phi_hi - quad[f.from].phi,
                   dx_to = quad[f.to].phi - quad[f.to].phi_lo;
      face.forward = {f.from,
                      f.to,
                      at(a_from, b_from - 1),
                      2.0 * dx_from / dphi,
                      1.0,
                      1.0 + 2.0 * dx_from / dphi};
      face.backward = {
          f.to, f.from, at(a_to, b_to + 1), 2.0 * dx_to / dphi, 1.0, 1.0 + 2.0 * dx_to / dphi};
    } else if (b_from == b_to && a_to == a_from + 1) {
      // mu face at mu_hi of `from`, in latitude; past a polar cap, across the pole.
      const double xi_from = latitude(a_from), xi_to = latitude(a_to),
                   xi_face = std::asin(quad[f.from].mu_hi);
      const double h = xi_to - xi_from;
      const bool cap_below = a_from == 0, cap_above = a_to == nm - 1;
      const std::size_t far_from = cap_below ? at(0, b_from + np / 2) : at(a_from - 1, b_from);
      const std::size_t far_to = cap_above ? at(nm - 1, b_to + np / 2) : at(a_to + 1, b_to);
      const double h_far_from =
          cap_below ? 2.0 * (xi_from + half_pi) : xi_from - latitude(a_from - 1);
      const double h_far_to = cap_above ? 2.0 * (half_pi - xi_to) : latitude(a_to + 1) - xi_to;
      face.forward = {f.from,         f.to,
                      far_from,       2.0 * (xi_face - xi_from) / h,
                      h / h_far_from, 1.0 + 2.0 * (xi_face - xi_from) / h_far_from};
      face.backward = {f.to,         f.from,
                       far_to,       2.0 * (xi_to - xi_face) / h,
                       h / h_far_to, 1.0 + 2.0 * (xi_to - xi_face) / h_far_to};
    } else {
      throw std::logic_error(
          "a refraction face that is neither a mu nor a phi face of the product quadrature");
    }
    faces_.push_back(face);
  }
}

void AngularReconstruction::ratios_of_cells(const double* psi, const double* gradient,
                                            std::size_t cells, std::size_t first, std::size_t count,
                                            const RatioTargets& targets) const {
  for (std::size_t f = 0; f < faces_.size(); ++f) {
    const Face& face = faces_[f];
    const Upwind& fw = face.forward;
    const Upwind& bw = face.backward;
    // Forward: from = up, to = across; backward: to = up, from = across.
    const double* L_from = psi + fw.up * cells;
    const double* L_to = psi + fw.across * cells;
    const double* L_far_f = psi + fw.far * cells;
    const double* L_far_b = psi + bw.far * cells;
    // The face's constants in locals: read through `face` they would be reloaded after
    // every store (which the compiler cannot tell apart from faces_).
    const double k0 = face.k[0], k1 = face.k[1], k2 = face.k[2];
    const double far_ratio_f = fw.h_over_far, far_ratio_b = bw.h_over_far;
    const double two_dx_f = fw.two_dx_over_h, two_dx_b = bw.two_dx_over_h;
    const double largest_f = fw.largest, largest_b = bw.largest;
    double* const to_f = targets.forward[f];
    double* const to_b = targets.backward[f];
    const std::size_t stride_f = targets.forward_stride[f], stride_b = targets.backward_stride[f];
    // Every row read and both slots written unconditionally, the divisions made in every
    // lane (by 1 where they are not needed): conditional loads, stores or divisions keep
    // the loop from vectorizing. The slot of the orientation a cell does not have is read
    // only with a zero rate there, so it may take this mu too.
#pragma omp simd
    for (std::size_t c = first; c < first + count; ++c) {
      const double* g = gradient + 3 * c;
      const bool forward = k0 * g[0] + k1 * g[1] + k2 * g[2] > 0.0;
      const double l_from = L_from[c], l_to = L_to[c], far_f = L_far_f[c], far_b = L_far_b[c];
      const double up = forward ? l_from : l_to, across = forward ? l_to : l_from;
      const double far = forward ? far_f : far_b;
      const double num = (forward ? far_ratio_f : far_ratio_b) * (up - far), den = across - up;
      // num den > 0 implies num + den has their sign: the ratio is positive and finite.
      const bool slope = num * den > 0.0;
      const double slope_theta = (forward ? two_dx_f : two_dx_b) * num / (slope ? num + den : 1.0);
      const double theta = slope ? (slope_theta < 1.0 ? slope_theta : 1.0) : 0.0;
      // A zero upwind value carries itself (mu = 1).
      const bool positive = up > 0.0;
      const double ratio = 1.0 + theta * den / (positive ? up : 1.0),
                   largest = forward ? largest_f : largest_b;
      const double bounded = ratio < 0.0 ? 0.0 : ratio > largest ? largest : ratio;
      to_f[c * stride_f] = positive ? bounded : 1.0;
      to_b[c * stride_b] = positive ? bounded : 1.0;
    }
  }
}

void AngularReconstruction::ratios(const double* psi, const double* gradient, std::size_t cells,
                                   const RatioTargets& targets, int threads) const {
  // Cells in chunks whose ordinates' psi stays in cache while every face passes over
  // them (a face reads four rows).
  const std::size_t chunk =
      std::clamp<std::size_t>(16384 / std::max<std::size_t>(ordinates_, 1), 8, 1024);
  const std::size_t chunks = (cells + chunk - 1) / chunk;
  const bool parallel = threads > 1 && cells * ordinates_ >= 65536;
#pragma omp parallel for schedule(static) num_threads(threads) if (parallel)
  for (std::size_t n = 0; n < chunks; ++n) {
    const std::size_t first = n * chunk;
    ratios_of_cells(psi, gradient, cells, first, std::min(chunk, cells - first), targets);
  }
}

}  // namespace ordinate
