// Source iteration + DSA in every regime (docs/physics.md, "DSA"): the diffusion form of
// each spatial scheme keeps the spectral radius at c = 0.9999 below 0.3 for cells from
// 0.01 to 100 mean free paths, 1D to 3D. Two checks that could fail independently:
//  * Fourier analysis on the infinite medium: the symbols of the transport schemes over
//    the code's quadrature and of the two diffusion forms (the textbook cell-centred
//    form, which this replaced, diverges: the same analysis must say so);
//  * the rate measured by the solver on media many mean free paths across (the ratio
//    of successive changes once the transient has passed).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <string>

#include "quadrature/product_quadrature.hpp"
#include "tests/support/deck_runner.hpp"

namespace {

using Complex = std::complex<double>;
constexpr double kC = 0.9999;
enum class Scheme { step, diamond };
enum class Form { consistent, cell_centred };

// Cell-average response of the sweep to a unit isotropic source in Fourier mode t
// (phase per cell along each axis), sigma_t = 1, cell width h:
//   diamond: psi (1 + sum_a 2 i Omega_a tan(t_a / 2) / h) = q
//   step:    psi (1 + sum_a (|Omega_a| (1 - cos t_a) + i Omega_a sin t_a) / h) = q
double transport_symbol(Scheme scheme, const ordinate::quadrature::ProductQuadrature& quad, int dim,
                        const double* t, double h) {
  Complex sum = 0.0;
  double weights = 0.0;
  for (const auto& o : quad.ordinates()) {
    Complex denominator = 1.0;
    for (int a = 0; a < dim; ++a) {
      const double w = o.omega[a];
      denominator += scheme == Scheme::diamond
                         ? Complex(0.0, 2.0 * w * std::tan(t[a] / 2.0) / h)
                         : Complex(std::abs(w) * (1.0 - std::cos(t[a])), w * std::sin(t[a])) / h;
    }
    sum += o.weight / denominator;
    weights += o.weight;
  }
  return sum.real() / weights;
}

// Symbol of the diffusion operator (sigma_t = 1, D = 1/3) divided into the correction.
double diffusion_symbol(Scheme scheme, Form form, int dim, const double* t, double h) {
  double s = 1.0 - kC;
  for (int a = 0; a < dim; ++a) {
    const double half = std::sin(t[a] / 2.0);
    if (form == Form::cell_centred)
      s += 4.0 / (3.0 * h * h) * half * half;
    else if (scheme == Scheme::diamond)
      s += 4.0 / (3.0 * h * h) * std::pow(std::tan(t[a] / 2.0), 2);
    else
      s += (1.0 - std::cos(t[a])) / (2.0 * h) + std::pow(std::sin(t[a]), 2) / (3.0 * h * h);
  }
  return s;
}

// max over modes of |c S + c (c S - 1) / A|: the error after one sweep and correction.
double fourier_spectral_radius(Scheme scheme, Form form, int dim, double h) {
  const ordinate::quadrature::ProductQuadrature quad(8, 16);
  const int n = dim == 3 ? 16 : 40;
  double worst = 0.0;
  int index[3] = {0, 0, 0};
  for (;;) {
    double t[3];
    for (int a = 0; a < dim; ++a) t[a] = 1e-3 + (std::numbers::pi - 2e-3) * index[a] / (n - 1);
    const double s = transport_symbol(scheme, quad, dim, t, h);
    worst = std::max(
        worst, std::abs(kC * s + kC * (kC * s - 1.0) / diffusion_symbol(scheme, form, dim, t, h)));
    int a = 0;
    while (a < dim && ++index[a] == n) index[a++] = 0;
    if (a == dim) break;
  }
  return worst;
}

const double kThicknesses[] = {0.01, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0};

TEST(Dsa, FourierSpectralRadiusBelowPointThreeAtEveryCellThickness) {
  for (Scheme scheme : {Scheme::step, Scheme::diamond})
    for (int dim = 1; dim <= 3; ++dim)
      for (double h : kThicknesses) {
        const double rho = fourier_spectral_radius(scheme, Form::consistent, dim, h);
        EXPECT_LE(rho, 0.3) << (scheme == Scheme::step ? "step" : "diamond") << " " << dim
                            << "D sigma dx " << h;
        std::printf("%-7s %dD sigma dx %6g: Fourier spectral radius %.3f\n",
                    scheme == Scheme::step ? "step" : "diamond", dim, h, rho);
      }
}

TEST(Dsa, FourierAnalysisSeesTheTextbookFormDiverge) {
  // The cell-centred seven-point form: fine in thin cells, unstable in thick ones.
  EXPECT_LT(fourier_spectral_radius(Scheme::diamond, Form::cell_centred, 3, 0.1), 0.3);
  EXPECT_GT(fourier_spectral_radius(Scheme::diamond, Form::cell_centred, 3, 10.0), 10.0);
  EXPECT_GT(fourier_spectral_radius(Scheme::step, Form::cell_centred, 3, 10.0), 2.0);
}

// A homogeneous medium n cells of sigma_t dx = h per axis, c = 0.9999, vacuum faces.
std::string medium(int dim, int n, double h, const char* scheme, int n_mu, int n_phi) {
  std::string cells = "[", lower = "[", upper = "[";
  for (int a = 0; a < dim; ++a) {
    cells += (a ? ", " : "") + std::to_string(n);
    lower += a ? ", 0.0" : "0.0";
    upper += (a ? ", " : "") + std::to_string(n * h);
  }
  return "[grid]\ncells = " + cells + "]\nlower = " + lower + "]\nupper = " + upper +
         "]\n[angles]\nn_mu = " + std::to_string(n_mu) + "\nn_phi = " + std::to_string(n_phi) +
         (dim == 1 ? "\npolar_axis = \"x\"" : "") +
         "\n[[region]]\nsigma_a = 1e-4\nsigma_s = 0.9999\nsource = 1.0\n[solver]\nscheme = \"" +
         scheme +
         "\"\nacceleration = \"dsa\"\ntolerance = 1e-10\nmax_iterations = 60\n[output]\nvtk = "
         "false\n";
}

struct MeasuredCase {
  int dim, cells;
  double h;
};

class DsaMeasured : public ::testing::TestWithParam<MeasuredCase> {};

TEST_P(DsaMeasured, RateOfSourceIterationWithDsaBelowPointThree) {
  const MeasuredCase m = GetParam();
  for (const char* scheme : {"step", "diamond"}) {
    const auto run = ordinate::testing::run_deck_text(
        medium(m.dim, m.cells, m.h, scheme, m.dim == 1 ? 8 : 4, 8));
    ASSERT_TRUE(run.result.converged) << scheme << ": " << run.result.diagnosis;
    const auto& change = run.result.change_history;
    double rate = 0.0;  // the slowest step after the first three
    for (std::size_t i = 3; i < change.size(); ++i)
      rate = std::max(rate, change[i] / change[i - 1]);
    EXPECT_LE(rate, 0.3) << scheme;
    EXPECT_LE(run.result.iterations, 20) << scheme;
    std::printf("%-7s %dD %d cells of sigma dx %g: %d iterations, measured rate %.3f\n", scheme,
                m.dim, m.cells, m.h, run.result.iterations, rate);
  }
}

// Media at least 20 mean free paths across, where a grid of that many cells is cheap.
INSTANTIATE_TEST_SUITE_P(Thicknesses, DsaMeasured,
                         ::testing::Values(MeasuredCase{1, 2000, 0.01}, MeasuredCase{1, 400, 0.1},
                                           MeasuredCase{1, 100, 1.0}, MeasuredCase{1, 100, 10.0},
                                           MeasuredCase{1, 100, 100.0}, MeasuredCase{2, 200, 0.1},
                                           MeasuredCase{2, 40, 1.0}, MeasuredCase{2, 40, 10.0},
                                           MeasuredCase{2, 40, 100.0}, MeasuredCase{3, 40, 0.5},
                                           MeasuredCase{3, 16, 2.0}, MeasuredCase{3, 16, 10.0},
                                           MeasuredCase{3, 16, 100.0}),
                         [](const ::testing::TestParamInfo<MeasuredCase>& param) {
                           char h[32];
                           std::snprintf(h, sizeof h, "%g", param.param.h);
                           std::string name = std::to_string(param.param.dim) + "D_" +
                                              std::to_string(param.param.cells) + "_cells_h" + h;
                           for (char& ch : name)
                             if (ch == '.') ch = 'p';
                           return name;
                         });

TEST(Dsa, HundredMeanFreePathBoxConvergesWithSourceIterationAndDsa) {
  const std::string deck =
      ordinate::testing::source_path("tests/stability/thick_diffusive_3d.toml");
  for (const char* scheme : {"step", "diamond"}) {
    const auto run = ordinate::testing::run_deck(
        deck, {"solver.acceleration=dsa", std::string("solver.scheme=") + scheme});
    ASSERT_TRUE(run.result.converged) << scheme << ": " << run.result.diagnosis;
    EXPECT_LE(run.result.iterations, 30) << scheme;
    EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-7) << scheme;
    std::printf("%s: SI + DSA %d iterations on the 100-mfp box\n", scheme, run.result.iterations);
  }
}

}  // namespace
