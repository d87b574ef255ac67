#include "solver/core/uncollided.hpp"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>
#include <numbers>

#include "quadrature/gauss_legendre.hpp"

namespace ordinate {

namespace {

constexpr double kFar = 2.0;  // a box this many sizes away gets a Gauss rule
constexpr int kOutwardPolar = 8, kOutwardAzimuthal = 16;  // tolerance >= kFineBelow
constexpr int kFinePolar = 16, kFineAzimuthal = 32;       // below it
constexpr double kFineBelow = 5e-3;
constexpr long kNear = 1;  // the neighbourhood integrated outward: x's cell +- this many

double distance_to_box(const glm::dvec3& x, const glm::dvec3& lo, const glm::dvec3& hi) {
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double e = std::max({lo[a] - x[a], 0.0, x[a] - hi[a]});
    d2 += e * e;
  }
  return std::sqrt(d2);
}

double box_size(const glm::dvec3& lo, const glm::dvec3& hi) {
  return std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
}

/// (1 - exp(-t)) / t, accurate as t -> 0.
double attenuated_length(double t) { return t < 1e-8 ? 1.0 - 0.5 * t : -std::expm1(-t) / t; }

void accumulate(double* out, double c, const glm::dvec3& w) {
  out[0] += c;
  out[1] += c * w.x, out[2] += c * w.y, out[3] += c * w.z;
  out[4] += c * w.x * w.x, out[5] += c * w.x * w.y, out[6] += c * w.x * w.z;
  out[7] += c * w.y * w.y, out[8] += c * w.y * w.z, out[9] += c * w.z * w.z;
}

}  // namespace

UncollidedIntegrator::UncollidedIntegrator(const UncollidedSources& s)
    : grid_(s.grid),
      bins_(s.bins),
      sigma_t_(s.sigma_t),
      source_(s.source),
      mirror_(s.mirror),
      walls_(s.walls) {
  for (int a = 0; a < 3; ++a) n_[a] = static_cast<long>(grid_.cells(a));
  for (int n = 2; n <= 3; ++n) {
    const quadrature::GaussLegendre g = quadrature::gauss_legendre(n);
    for (int i = 0; i < n; ++i) {
      gauss_nodes_[n].push_back(0.5 * (g.nodes[i] + 1.0));
      gauss_weights_[n].push_back(0.5 * g.weights[i]);
    }
  }
  // Outward directions: Gauss in mu times equal steps in phi, weights summing to 4 pi.
  auto product = [](int polar, int azimuthal, std::vector<glm::dvec3>& dirs,
                    std::vector<double>& weights) {
    const quadrature::GaussLegendre mu = quadrature::gauss_legendre(polar);
    for (int i = 0; i < polar; ++i)
      for (int j = 0; j < azimuthal; ++j) {
        const double phi = 2.0 * std::numbers::pi * (j + 0.5) / azimuthal;
        const double sine = std::sqrt(1.0 - mu.nodes[i] * mu.nodes[i]);
        dirs.push_back({sine * std::cos(phi), sine * std::sin(phi), mu.nodes[i]});
        weights.push_back(mu.weights[i] * 2.0 * std::numbers::pi / azimuthal);
      }
  };
  product(kOutwardPolar, kOutwardAzimuthal, directions_, direction_weights_);
  product(kFinePolar, kFineAzimuthal, fine_directions_, fine_direction_weights_);
  build_boxes();
}

std::size_t UncollidedIntegrator::real_cell(long i, long j, long k) const {
  long r[3] = {i, j, k};
  for (int a = 0; a < 3; ++a) {
    if (r[a] < 0) r[a] = -1 - r[a];
    if (r[a] >= n_[a]) r[a] = 2 * n_[a] - 1 - r[a];
    r[a] = std::clamp(r[a], 0L, n_[a] - 1);
  }
  return grid_.index(static_cast<std::size_t>(r[0]), static_cast<std::size_t>(r[1]),
                     static_cast<std::size_t>(r[2]));
}

std::vector<UncollidedIntegrator::Box> UncollidedIntegrator::uniform_boxes() const {
  const std::size_t nc = grid_.cell_count();
  auto same_emission = [&](std::size_t a, std::size_t b) {
    for (std::size_t g = 0; g < bins_; ++g)
      if (source_[g * nc + a] != source_[g * nc + b]) return false;
    return true;
  };
  auto emits = [&](std::size_t c) {
    for (std::size_t g = 0; g < bins_; ++g)
      if (source_[g * nc + c] != 0.0) return true;
    return false;
  };
  // Blocks of cells of one emission value: from the bounding box of the emitting cells,
  // split in halves along the longest side until each part emits uniformly (or not at
  // all). Few, large boxes: each costs rays at every target.
  std::array<long, 3> low = n_, high{0, 0, 0};
  for (long k = 0; k < n_[2]; ++k)
    for (long j = 0; j < n_[1]; ++j)
      for (long i = 0; i < n_[0]; ++i)
        if (emits(grid_.index(static_cast<std::size_t>(i), static_cast<std::size_t>(j),
                              static_cast<std::size_t>(k)))) {
          const long at[3] = {i, j, k};
          for (int a = 0; a < 3; ++a)
            low[a] = std::min(low[a], at[a]), high[a] = std::max(high[a], at[a] + 1);
        }
  std::vector<Box> real;
  using Range = std::array<std::array<long, 3>, 2>;
  std::vector<Range> stack;
  if (high[0] > low[0]) stack.push_back(Range{low, high});
  while (!stack.empty()) {
    const auto [first, last] = stack.back();
    stack.pop_back();
    bool any = false, all = true, same = true;
    std::size_t reference = 0;
    for (long k = first[2]; k < last[2]; ++k)
      for (long j = first[1]; j < last[1]; ++j)
        for (long i = first[0]; i < last[0]; ++i) {
          const std::size_t c =
              grid_.index(static_cast<std::size_t>(i), static_cast<std::size_t>(j),
                          static_cast<std::size_t>(k));
          if (!emits(c)) {
            all = false;
          } else if (!any) {
            reference = c, any = true;
          } else if (!same_emission(c, reference)) {
            same = false;
          }
        }
    const bool uniform = any && all && same;
    if (!any) continue;
    if (uniform) {
      Box b;
      for (int a = 0; a < 3; ++a) {
        b.lo[a] = grid_.lower(a) + static_cast<double>(first[a]) * grid_.spacing(a);
        b.hi[a] = grid_.lower(a) + static_cast<double>(last[a]) * grid_.spacing(a);
      }
      b.first = first, b.last = last, b.emission = reference, b.depth = 0;
      real.push_back(b);
      continue;
    }
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (last[a] - first[a] > last[axis] - first[axis]) axis = a;
    const long mid = (first[axis] + last[axis]) / 2;
    auto upper_first = first, lower_last = last;
    upper_first[axis] = mid, lower_last[axis] = mid;
    stack.push_back({first, lower_last});
    stack.push_back({upper_first, last});
  }
  return real;
}

void UncollidedIntegrator::build_boxes() {
  const std::vector<Box> real = uniform_boxes();
  // Images across the reflective faces: every combination of the mirrored axes.
  for (int mask = 0; mask < 8; ++mask) {
    bool valid = true;
    for (int a = 0; a < 3; ++a)
      if ((mask >> a & 1) && !mirror_[2 * a] && !mirror_[2 * a + 1]) valid = false;
    if (!valid) continue;
    for (std::size_t w = 0; w < walls_.size(); ++w) {
      const int f = walls_[w].face, axis = f / 2;
      Patch p{{grid_.lower(0), grid_.lower(1), grid_.lower(2)},
              {grid_.upper(0), grid_.upper(1), grid_.upper(2)},
              axis,
              w,
              0};
      p.lo[axis] = p.hi[axis] = f % 2 ? grid_.upper(axis) : grid_.lower(axis);
      for (int a = 0; a < 3; ++a) {
        if (!(mask >> a & 1)) continue;
        const double plane = mirror_[2 * a] ? grid_.lower(a) : grid_.upper(a);
        const double lo = 2.0 * plane - p.hi[a], hi = 2.0 * plane - p.lo[a];
        p.lo[a] = lo, p.hi[a] = hi;
      }
      patches_.push_back(p);
    }
    for (Box b : real) {
      for (int a = 0; a < 3; ++a) {
        if (!(mask >> a & 1)) continue;
        const bool at_lower = mirror_[2 * a];
        const double plane = at_lower ? grid_.lower(a) : grid_.upper(a);
        const double lo = 2.0 * plane - b.hi[a], hi = 2.0 * plane - b.lo[a];
        b.lo[a] = lo, b.hi[a] = hi;
        const long f = at_lower ? -b.last[a] : 2 * n_[a] - b.last[a];
        const long l = at_lower ? -b.first[a] : 2 * n_[a] - b.first[a];
        b.first[a] = f, b.last[a] = l;
      }
      boxes_.push_back(b);
    }
  }
}

void UncollidedIntegrator::add_moments_at(const glm::dvec3& x, double tolerance,
                                          double* out) const {
  std::size_t rays = 0;
  // The scale the tolerance refers to: G at x from a 2-point rule on every box at least
  // its size away, and q times the size (the order of G inside a box) for the others.
  const std::size_t nc = grid_.cell_count();
  std::vector<double> scratch(bins_ * kMoments);
  double scale = 0.0;
  // Each box's 2-point rule, kept for its first accuracy test below.
  std::vector<double> coarse(boxes_.size() * bins_ * kMoments, 0.0);
  std::vector<char> has_coarse(boxes_.size(), 0);
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    const Box& b = boxes_[i];
    const double size = box_size(b.lo, b.hi);
    if (distance_to_box(x, b.lo, b.hi) >= size) {
      double* rule = coarse.data() + i * bins_ * kMoments;
      gauss(b, 2, x, rule);
      rays += 8;
      has_coarse[i] = 1;
      for (std::size_t g = 0; g < bins_; ++g) scale += rule[g * kMoments];
    } else {
      for (std::size_t g = 0; g < bins_; ++g) scale += source_[g * nc + b.emission] * size;
    }
  }
  for (const Patch& p : patches_) {
    const double size = box_size(p.lo, p.hi);
    if (distance_to_box(x, p.lo, p.hi) >= size) {
      std::fill(scratch.begin(), scratch.end(), 0.0);
      gauss(p, 2, x, scratch.data());
      rays += 4;
      for (std::size_t g = 0; g < bins_; ++g) scale += scratch[g * kMoments];
    } else {
      for (std::size_t g = 0; g < bins_; ++g)
        scale += 2.0 * std::numbers::pi * walls_[p.wall].radiance[g];
    }
  }
  Accuracy accuracy{tolerance * scale, {}, {}, tolerance < kFineBelow};
  for (int a = 0; a < 3; ++a) {  // x's cell and its neighbours, within the unfolded grid
    const long c = std::clamp(
        static_cast<long>(std::floor((x[a] - grid_.lower(a)) / grid_.spacing(a))), 0L, n_[a] - 1);
    const long lowest = mirror_[static_cast<std::size_t>(2 * a)] ? -n_[a] : 0;
    const long highest = mirror_[static_cast<std::size_t>(2 * a + 1)] ? 2 * n_[a] : n_[a];
    accuracy.near_first[a] = std::max(c - kNear, lowest);
    accuracy.near_last[a] = std::min(c + kNear + 1, highest);
  }
  if (!boxes_.empty()) near_field(x, accuracy, out, rays);
  for (std::size_t i = 0; i < boxes_.size(); ++i)
    integrate(boxes_[i], x, accuracy, out, rays,
              has_coarse[i] ? coarse.data() + i * bins_ * kMoments : nullptr);
  for (const Patch& p : patches_) integrate(p, x, accuracy, out, rays);
  rays_ += rays;
}

bool UncollidedIntegrator::kept(const std::vector<double>& coarse, const std::vector<double>& fine,
                                const Accuracy& accuracy, bool last_level, double* out) const {
  double difference = 0.0;
  for (std::size_t g = 0; g < bins_; ++g)
    difference += std::abs(fine[g * kMoments] - coarse[g * kMoments]);
  if (difference > accuracy.absolute && !last_level) return false;
  for (std::size_t i = 0; i < fine.size(); ++i) out[i] += fine[i];
  return true;
}

void UncollidedIntegrator::integrate(const Box& box, const glm::dvec3& x, const Accuracy& accuracy,
                                     double* out, std::size_t& rays,
                                     const double* known_coarse) const {
  // Cells of the neighbourhood of x are integrated outward from x (near_field): a block
  // inside it is skipped, one across its edge split along cell faces.
  bool inside = box.depth == 0, overlaps = box.depth == 0;
  for (int a = 0; a < 3 && box.depth == 0; ++a) {
    inside =
        inside && box.first[a] >= accuracy.near_first[a] && box.last[a] <= accuracy.near_last[a];
    overlaps =
        overlaps && box.first[a] < accuracy.near_last[a] && box.last[a] > accuracy.near_first[a];
  }
  if (inside) return;
  const double size = box_size(box.lo, box.hi), distance = distance_to_box(x, box.lo, box.hi);
  if (!overlaps && (distance >= kFar * size || box.depth == kMaxDepth)) {
    // Two rules; the 3-point one is kept where they agree to the tolerance. They
    // disagree where the attenuation has a kink inside the box (the edge of an
    // absorbing source seen at a slant): splitting the box moves the kink into one part.
    std::vector<double> coarse(bins_ * kMoments, 0.0), fine(bins_ * kMoments, 0.0);
    if (known_coarse) {
      std::copy_n(known_coarse, coarse.size(), coarse.begin());
    } else {
      gauss(box, 2, x, coarse.data());
      rays += 8;
    }
    gauss(box, 3, x, fine.data());
    rays += 27;
    if (kept(coarse, fine, accuracy, box.depth == kMaxDepth, out)) return;
  }
  if (box.depth == 0 &&
      (box.last[0] - box.first[0]) * (box.last[1] - box.first[1]) * (box.last[2] - box.first[2]) >
          1) {
    // A block of cells: into (up to) eight blocks along cell faces, halving its size.
    std::array<long, 3> mid;
    for (int a = 0; a < 3; ++a) mid[a] = box.first[a] + (box.last[a] - box.first[a]) / 2;
    for (int corner = 0; corner < 8; ++corner) {
      Box part = box;
      bool empty = false;
      for (int a = 0; a < 3; ++a) {
        const bool upper = corner >> a & 1;
        part.first[a] = upper ? mid[a] : box.first[a];
        part.last[a] = upper ? box.last[a] : mid[a];
        empty = empty || part.last[a] <= part.first[a];
        part.lo[a] = grid_.lower(a) + static_cast<double>(part.first[a]) * grid_.spacing(a);
        part.hi[a] = grid_.lower(a) + static_cast<double>(part.last[a]) * grid_.spacing(a);
      }
      if (!empty) integrate(part, x, accuracy, out, rays);
    }
    return;
  }
  if (box.depth < kMaxDepth) {
    const glm::dvec3 mid = 0.5 * (box.lo + box.hi);
    for (int corner = 0; corner < 8; ++corner) {
      Box part = box;
      part.depth = box.depth + 1;
      for (int a = 0; a < 3; ++a) {
        const bool upper = corner >> a & 1;
        part.lo[a] = upper ? mid[a] : box.lo[a];
        part.hi[a] = upper ? box.hi[a] : mid[a];
      }
      integrate(part, x, accuracy, out, rays);
    }
  }
}

void UncollidedIntegrator::near_field(const glm::dvec3& x, const Accuracy& accuracy, double* out,
                                      std::size_t& rays) const {
  // Along each direction from x, through the cells of the neighbourhood: each segment
  // adds q e^(-tau) (1 - e^(-sigma l)) / sigma exactly (r^2 dOmega dr = dy absorbs 1/r^2).
  const std::size_t nc = grid_.cell_count();
  const std::vector<glm::dvec3>& directions = accuracy.fine ? fine_directions_ : directions_;
  const std::vector<double>& weights = accuracy.fine ? fine_direction_weights_ : direction_weights_;
  std::vector<double> tau(bins_);
  for (std::size_t d = 0; d < directions.size(); ++d) {
    const glm::dvec3 w = directions[d];
    long cell[3], step[3];
    double t_max[3], t_delta[3];
    for (int a = 0; a < 3; ++a) {
      const double h = grid_.spacing(a), lo = grid_.lower(a);
      cell[a] = std::clamp(static_cast<long>(std::floor((x[a] - lo) / h)), 0L, n_[a] - 1);
      if (w[a] > 0.0) {
        step[a] = 1, t_max[a] = (lo + static_cast<double>(cell[a] + 1) * h - x[a]) / w[a],
        t_delta[a] = h / w[a];
      } else if (w[a] < 0.0) {
        step[a] = -1, t_max[a] = (lo + static_cast<double>(cell[a]) * h - x[a]) / w[a],
        t_delta[a] = -h / w[a];
      } else {
        step[a] = 0, t_max[a] = t_delta[a] = std::numeric_limits<double>::infinity();
      }
    }
    std::fill(tau.begin(), tau.end(), 0.0);
    double t = 0.0;
    for (;;) {
      bool within = true;
      for (int a = 0; a < 3; ++a)
        within = within && cell[a] >= accuracy.near_first[a] && cell[a] < accuracy.near_last[a];
      if (!within) break;
      const int a =
          t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
      const double length = std::max(t_max[a] - t, 0.0);
      const std::size_t c = real_cell(cell[0], cell[1], cell[2]);
      for (std::size_t g = 0; g < bins_; ++g) {
        const double sigma = sigma_t_[g * nc + c], q = source_[g * nc + c];
        if (q != 0.0)
          accumulate(
              out + g * kMoments,
              q * weights[d] * std::exp(-tau[g]) * length * attenuated_length(sigma * length), -w);
        tau[g] += sigma * length;
      }
      t = t_max[a];
      cell[a] += step[a];
      t_max[a] += t_delta[a];
    }
  }
  rays += directions.size();
}

void UncollidedIntegrator::gauss(const Box& box, int n, const glm::dvec3& x, double* out) const {
  const std::size_t nc = grid_.cell_count();
  const glm::dvec3 extent = box.hi - box.lo;
  const double volume = extent.x * extent.y * extent.z;
  double tau[64];
  std::vector<double> tau_heap;
  double* t = bins_ <= 64 ? tau : (tau_heap.resize(bins_), tau_heap.data());
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 y = box.lo + extent * glm::dvec3(gauss_nodes_[n][i], gauss_nodes_[n][j],
                                                          gauss_nodes_[n][k]);
        const glm::dvec3 d = x - y;
        const double r2 = glm::dot(d, d);
        if (r2 == 0.0) continue;
        const double weight =
            gauss_weights_[n][i] * gauss_weights_[n][j] * gauss_weights_[n][k] * volume / r2;
        const glm::dvec3 w = d / std::sqrt(r2);
        optical_depth(y, x, t);
        for (std::size_t g = 0; g < bins_; ++g)
          accumulate(out + g * kMoments, source_[g * nc + box.emission] * weight * std::exp(-t[g]),
                     w);
      }
}

void UncollidedIntegrator::integrate(const Patch& patch, const glm::dvec3& x,
                                     const Accuracy& accuracy, double* out,
                                     std::size_t& rays) const {
  const double size = box_size(patch.lo, patch.hi),
               distance = distance_to_box(x, patch.lo, patch.hi);
  if (distance >= kFar * size || patch.depth == kMaxPatchDepth) {
    std::vector<double> coarse(bins_ * kMoments, 0.0), fine(bins_ * kMoments, 0.0);
    gauss(patch, 2, x, coarse.data());
    gauss(patch, 3, x, fine.data());
    rays += 13;
    if (kept(coarse, fine, accuracy, patch.depth == kMaxPatchDepth, out)) return;
  }
  const int b = (patch.axis + 1) % 3, e = (patch.axis + 2) % 3;
  const double mb = 0.5 * (patch.lo[b] + patch.hi[b]), me = 0.5 * (patch.lo[e] + patch.hi[e]);
  for (int corner = 0; corner < 4; ++corner) {
    Patch part = patch;
    part.depth = patch.depth + 1;
    (corner & 1 ? part.lo[b] : part.hi[b]) = mb;
    (corner & 2 ? part.lo[e] : part.hi[e]) = me;
    integrate(part, x, accuracy, out, rays);
  }
}

void UncollidedIntegrator::gauss(const Patch& patch, int n, const glm::dvec3& x,
                                 double* out) const {
  const int b = (patch.axis + 1) % 3, e = (patch.axis + 2) % 3;
  const double area = (patch.hi[b] - patch.lo[b]) * (patch.hi[e] - patch.lo[e]);
  double tau[64];
  std::vector<double> tau_heap;
  double* t = bins_ <= 64 ? tau : (tau_heap.resize(bins_), tau_heap.data());
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      glm::dvec3 y = patch.lo;
      y[b] += (patch.hi[b] - patch.lo[b]) * gauss_nodes_[n][i];
      y[e] += (patch.hi[e] - patch.lo[e]) * gauss_nodes_[n][j];
      const glm::dvec3 d = x - y;
      const double r2 = glm::dot(d, d);
      if (r2 == 0.0) continue;
      const double r = std::sqrt(r2);
      const double weight =
          gauss_weights_[n][i] * gauss_weights_[n][j] * area * std::abs(d[patch.axis]) / (r2 * r);
      if (weight == 0.0) continue;
      optical_depth(y, x, t);
      for (std::size_t g = 0; g < bins_; ++g)
        accumulate(out + g * kMoments, walls_[patch.wall].radiance[g] * weight * std::exp(-t[g]),
                   d / r);
    }
}

void UncollidedIntegrator::optical_depth(const glm::dvec3& y, const glm::dvec3& x,
                                         double* tau) const {
  const std::size_t nc = grid_.cell_count();
  std::fill(tau, tau + bins_, 0.0);
  const glm::dvec3 d = x - y;
  const double length = std::sqrt(glm::dot(d, d));
  long cell[3], step[3], end[3];
  double t_max[3], t_delta[3];
  for (int a = 0; a < 3; ++a) {
    const double h = grid_.spacing(a), lo = grid_.lower(a);
    cell[a] = static_cast<long>(std::floor((y[a] - lo) / h));
    end[a] = std::clamp(static_cast<long>(std::floor((x[a] - lo) / h)), 0L, n_[a] - 1);
    if (d[a] > 0.0) {
      step[a] = 1;
      t_max[a] = (lo + static_cast<double>(cell[a] + 1) * h - y[a]) / d[a];
      t_delta[a] = h / d[a];
    } else if (d[a] < 0.0) {
      step[a] = -1;
      t_max[a] = (lo + static_cast<double>(cell[a]) * h - y[a]) / d[a];
      t_delta[a] = -h / d[a];
    } else {
      step[a] = 0;
      t_max[a] = t_delta[a] = std::numeric_limits<double>::infinity();
    }
  }
  double t = 0.0;
  // At most one step per cell boundary crossed, plus one: a bound against round-off.
  long budget = 4;
  for (int a = 0; a < 3; ++a) budget += std::abs(end[a] - cell[a]) + 1;
  while (budget-- > 0) {
    int a = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    const double next = std::min(t_max[a], 1.0);
    const double segment = (next - t) * length;
    const std::size_t c = real_cell(cell[0], cell[1], cell[2]);
    for (std::size_t g = 0; g < bins_; ++g) tau[g] += sigma_t_[g * nc + c] * segment;
    if (next >= 1.0) break;
    t = next;
    cell[a] += step[a];
    t_max[a] += t_delta[a];
  }
}

}  // namespace ordinate
