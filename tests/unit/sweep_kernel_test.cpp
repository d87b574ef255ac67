// The sweep kernel alone: values computable by hand, and exponential attenuation.
#include "solver/sweep/sweep_kernel.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

using namespace ordinate;

namespace {

/// A batch of real lanes padded to whole registers as the solver pads them: padding
/// copies lane 0's coefficients and has zero source and moment weight.
struct PaddedBatch {
  int lanes;
  std::vector<double> coefficient[3], source_basis, moment_basis, x_face, y_face, z_face, scratch;
  PaddedBatch(const std::vector<std::array<double, 3>>& a, const std::vector<double>& weights,
              std::size_t x_cells, std::size_t y_cells, std::size_t z_cells)
      : lanes(static_cast<int>((a.size() + sweep::kLaneWidth - 1) / sweep::kLaneWidth *
                               sweep::kLaneWidth)) {
    for (int l = 0; l < lanes; ++l) {
      const bool real = static_cast<std::size_t>(l) < a.size();
      for (int k = 0; k < 3; ++k) coefficient[k].push_back(a[real ? l : 0][k]);
      source_basis.push_back(real ? 1.0 : 0.0);
      moment_basis.push_back(real ? weights[l] : 0.0);
    }
    x_face.assign(x_cells * lanes, 0.0);
    y_face.assign(y_cells * lanes, 0.0);
    z_face.assign(z_cells * lanes, 0.0);
    scratch.assign(static_cast<std::size_t>(sweep::kScratchPerLane * lanes), 0.0);
  }
  /// Sets face cell i of lane l on every face array of `face`.
  void set_faces(std::vector<double>& face, std::size_t cells, int real, double value) {
    for (std::size_t i = 0; i < cells; ++i)
      for (int l = 0; l < real; ++l) face[i * lanes + l] = value;
  }
  sweep::BatchSweep job(const double* sigma_t, const double* source, double* moments,
                        const bool (&positive)[3]) {
    sweep::BatchSweep j;
    j.lanes = lanes;
    for (int k = 0; k < 3; ++k)
      j.positive[k] = positive[k], j.coefficient[k] = coefficient[k].data();
    j.sigma_t = sigma_t;
    j.source = source;
    j.source_basis = source_basis.data();
    j.moments = moments;
    j.moment_basis = moment_basis.data();
    j.x_face = x_face.data(), j.y_face = y_face.data(), j.z_face = z_face.data();
    j.scratch = scratch.data();
    return j;
  }
};

/// One ordinate through a slab of cells.
struct OneDimensionalSweep {
  std::vector<double> sigma_t, source, moments;
  double x_out = 0.0;
  OneDimensionalSweep(std::size_t n, double sigma, double q)
      : sigma_t(n, sigma), source(n, q), moments(n, 0.0) {}
  sweep::SweepCounters run(double omega_x, double inflow, double dx, SpatialScheme scheme) {
    std::fill(moments.begin(), moments.end(), 0.0);
    PaddedBatch batch({{std::abs(omega_x) / dx, 0.0, 0.0}}, {1.0}, 1, sigma_t.size(),
                      sigma_t.size());
    batch.x_face[0] = inflow;
    const bool positive[3] = {omega_x > 0.0, true, true};
    const auto counters = sweep::sweep_batch(
        {sigma_t.size(), 1, 1, dx, 1.0, 1.0},
        batch.job(sigma_t.data(), source.data(), moments.data(), positive), 1, scheme);
    x_out = batch.x_face[0];
    return counters;
  }
};

TEST(SweepKernel, StepMatchesHandComputedCells) {
  // mu = 0.5, dx = 1, sigma_t = 1, q = 1, inflow 2:
  // psi_1 = (1 + 0.5 * 2) / 1.5 = 4/3; psi_2 = (1 + 0.5 * 4/3) / 1.5 = 10/9.
  OneDimensionalSweep s(2, 1.0, 1.0);
  s.run(0.5, 2.0, 1.0, SpatialScheme::step);
  EXPECT_NEAR(s.moments[0], 4.0 / 3.0, 1e-15);
  EXPECT_NEAR(s.moments[1], 10.0 / 9.0, 1e-15);
  EXPECT_NEAR(s.x_out, 10.0 / 9.0, 1e-15);
}

TEST(SweepKernel, DiamondMatchesHandComputedCellsAndSweepsBackward) {
  // Backward (mu = -0.5): enters at the right. Diamond: psi = (q + 2 a in)/(sigma + 2 a), a = 0.5.
  // Cell 1: psi = (1 + 2) / 2 = 1.5, out = 1; cell 0: psi = (1 + 1)/2 = 1, out = 1.
  OneDimensionalSweep s(2, 1.0, 1.0);
  const auto counters = s.run(-0.5, 2.0, 1.0, SpatialScheme::diamond);
  EXPECT_NEAR(s.moments[1], 1.5, 1e-15);
  EXPECT_NEAR(s.moments[0], 1.0, 1e-15);
  EXPECT_NEAR(s.x_out, 1.0, 1e-15);
  EXPECT_EQ(counters.negative_fixups, 0u);
}

TEST(SweepKernel, DiamondFixupKeepsOutflowNonNegativeAndBalance) {
  // Thick cell: diamond outflow 2 psi - in would be negative.
  OneDimensionalSweep s(1, 100.0, 0.0);
  const auto counters = s.run(1.0, 1.0, 1.0, SpatialScheme::diamond);
  EXPECT_EQ(counters.negative_fixups, 1u);
  EXPECT_GE(s.x_out, 0.0);
  // Balance: mu (out - in) / dx + sigma psi = q.
  EXPECT_NEAR(1.0 * (s.x_out - 1.0) + 100.0 * s.moments[0], 0.0, 1e-14);
}

TEST(SweepKernel, PureAbsorberReproducesExponentialForEachDirection) {
  const double sigma = 2.0, length = 1.0;
  const std::size_t n = 4000;  // diamond's error is about tau^3 / (12 n^2): 4e-5 at tau = 20
  for (double mu : {1.0, 0.7, 0.3, 0.1, -0.4}) {
    OneDimensionalSweep s(n, sigma, 0.0);
    s.run(mu, 1.0, length / n, SpatialScheme::diamond);
    const double exact = std::exp(-sigma * length / std::abs(mu));
    EXPECT_NEAR(s.x_out / exact, 1.0, 2e-4) << "mu = " << mu;
  }
}

TEST(SweepKernel, ThreeDimensionalUniformSolutionIsQOverSigma) {
  // With inflow q/sigma on all faces, the exact and discrete solutions are q/sigma, for
  // every lane of a batch whatever its direction cosines.
  const std::size_t n = 4;
  std::vector<double> sigma(n * n * n, 2.0), q(n * n * n, 3.0), m(n * n * n, 0.0);
  const std::vector<std::array<double, 3>> a = {{0.48 / 0.1, 0.6 / 0.2, 0.64 / 0.3},
                                                {0.3 / 0.1, 0.8 / 0.2, 0.52 / 0.3},
                                                {0.9 / 0.1, 0.1 / 0.2, 0.42 / 0.3}};
  for (auto scheme : {SpatialScheme::step, SpatialScheme::diamond}) {
    std::fill(m.begin(), m.end(), 0.0);
    PaddedBatch batch(a, {0.2, 0.3, 0.5}, n * n, n * n, n * n);
    batch.set_faces(batch.x_face, n * n, 3, 1.5);
    batch.set_faces(batch.y_face, n * n, 3, 1.5);
    batch.set_faces(batch.z_face, n * n, 3, 1.5);
    const bool positive[3] = {false, true, false};
    sweep::sweep_batch({n, n, n, 0.1, 0.2, 0.3},
                       batch.job(sigma.data(), q.data(), m.data(), positive), 3, scheme);
    for (double v : m) EXPECT_NEAR(v, 1.5, 1e-14);
    for (std::size_t i = 0; i < n * n; ++i)
      for (int l = 0; l < 3; ++l) EXPECT_NEAR(batch.x_face[i * batch.lanes + l], 1.5, 1e-14);
  }
}

TEST(SweepKernel, LanesOfABatchEqualTheirOwnSingleOrdinateSweeps) {
  // Lanes are independent: a batch of two directions gives each the moments it gives alone.
  const std::size_t n = 5;
  std::vector<double> sigma(n * n, 1.0), q(n * n);
  for (std::size_t c = 0; c < n * n; ++c) q[c] = 1.0 + 0.1 * static_cast<double>(c);
  auto run = [&](const std::vector<std::array<double, 3>>& a) {
    std::vector<double> m(n * n, 0.0);
    PaddedBatch batch(a, std::vector<double>(a.size(), 1.0), n, n, 1);
    const int real = static_cast<int>(a.size());
    batch.set_faces(batch.x_face, n, real, 0.7);
    batch.set_faces(batch.y_face, n, real, 0.2);
    const bool positive[3] = {true, true, true};
    sweep::sweep_batch({n, n, 1, 0.1, 0.1, 1.0},
                       batch.job(sigma.data(), q.data(), m.data(), positive), 2,
                       SpatialScheme::diamond);
    return m;
  };
  const auto together = run({{3.0, 1.0, 0.0}, {1.0, 4.0, 0.0}});
  const auto a = run({{3.0, 1.0, 0.0}}), b = run({{1.0, 4.0, 0.0}});
  for (std::size_t c = 0; c < n * n; ++c) EXPECT_NEAR(together[c], a[c] + b[c], 1e-13);
}

}  // namespace

namespace {

// Many moment terms (harmonics): accumulated a register of terms per lane
// (moment_basis_by_term) or per term across lanes, the moments agree to round-off.
TEST(SweepKernel, MomentsByTermEqualMomentsByLane) {
  const std::size_t n = 5;
  const int real = 11, terms = 19;
  std::vector<std::array<double, 3>> a;
  std::vector<double> weights;
  for (int l = 0; l < real; ++l) {
    a.push_back({0.3 + 0.1 * l, 0.2 + 0.05 * l, 0.7 - 0.03 * l});
    weights.push_back(0.1 + 0.01 * l);
  }
  PaddedBatch batch(a, weights, n * n, n * n, n * n);
  const int L = batch.lanes,
            padded = (terms + sweep::kLaneWidth - 1) / sweep::kLaneWidth * sweep::kLaneWidth;
  std::vector<double> by_lane(static_cast<std::size_t>(terms * L), 0.0),
      by_term(static_cast<std::size_t>(L * padded), 0.0);
  for (int t = 0; t < terms; ++t)
    for (int l = 0; l < real; ++l) {
      const double value = std::cos(0.7 * t + 1.3 * l) * weights[static_cast<std::size_t>(l)];
      by_lane[static_cast<std::size_t>(t * L + l)] = value;
      by_term[static_cast<std::size_t>(l * padded + t)] = value;
    }
  std::vector<double> sigma(n * n * n, 1.3), source(n * n * n, 0.8);
  std::vector<double> first(n * n * n * terms, 0.0), second(first.size(), 0.0);
  const bool positive[3] = {true, false, true};
  for (int pass = 0; pass < 2; ++pass) {
    std::fill(batch.x_face.begin(), batch.x_face.end(), 0.0);
    std::fill(batch.y_face.begin(), batch.y_face.end(), 0.0);
    std::fill(batch.z_face.begin(), batch.z_face.end(), 0.0);
    sweep::BatchSweep job =
        batch.job(sigma.data(), source.data(), pass ? second.data() : first.data(), positive);
    job.moment_basis = by_lane.data();
    job.moment_terms = terms;
    if (pass) job.moment_basis_by_term = by_term.data();
    sweep::sweep_batch({n, n, n, 0.2, 0.2, 0.2}, job, 3, SpatialScheme::diamond);
  }
  double largest = 0.0;
  for (double v : first) largest = std::max(largest, std::abs(v));
  ASSERT_GT(largest, 0.0);
  for (std::size_t i = 0; i < first.size(); ++i)
    EXPECT_NEAR(second[i], first[i], 1e-13 * largest) << i;
}

}  // namespace

TEST(SweepKernel, UpwindOrdersSortEveryCellsLanesByOmegaDotGradient) {
  // A refracting batch solves each cell's lanes in increasing omega . g: every cell's
  // order is a permutation sorted by that key, whatever the row it starts or the cell
  // before it (gradients that turn from cell to cell, a zero gradient, ties).
  const int lanes = 37;
  const std::size_t row = 5, cells = 4 * row;
  std::vector<double> direction, gradient;
  for (int l = 0; l < lanes; ++l) {
    const double mu = -1.0 + (2.0 * l + 1.0) / lanes, phi = 2.4 * l, s = std::sqrt(1.0 - mu * mu);
    direction.insert(direction.end(), {s * std::cos(phi), s * std::sin(phi), mu});
  }
  for (std::size_t c = 0; c < cells; ++c) {
    const double t = 1.3 * static_cast<double>(c);
    if (c == 7)
      gradient.insert(gradient.end(), {0.0, 0.0, 0.0});
    else
      gradient.insert(gradient.end(), {std::cos(t), std::sin(t), 0.4 * std::cos(2.0 * t)});
  }
  const std::vector<std::uint16_t> orders =
      sweep::upwind_orders(direction.data(), lanes, gradient.data(), cells, row);
  ASSERT_EQ(orders.size(), cells * static_cast<std::size_t>(lanes));
  for (std::size_t c = 0; c < cells; ++c) {
    const double* g = gradient.data() + 3 * c;
    std::vector<bool> seen(lanes, false);
    double previous = -INFINITY;
    for (int n = 0; n < lanes; ++n) {
      const int l = orders[c * static_cast<std::size_t>(lanes) + static_cast<std::size_t>(n)];
      ASSERT_LT(l, lanes);
      EXPECT_FALSE(seen[l]) << "cell " << c << " lists lane " << l << " twice";
      seen[l] = true;
      const double* w = direction.data() + 3 * l;
      const double key = w[0] * g[0] + w[1] * g[1] + w[2] * g[2];
      EXPECT_LE(previous, key) << "cell " << c << ", position " << n;
      previous = key;
    }
  }
}
