// The curved-ray integrator against closed forms of the ray equation
// d/ds (eta dr/ds) = grad eta: straight lines, harmonic rays of a parabolic index, the
// Luneburg lens's focus on its rim, catenaries of a linear index, Snell's law and total
// reflection at an index jump; and the cells' path lengths.
#include "solver/rays/ray_path.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>
#include <string>

namespace {

using ordinate::FaceKind;
using ordinate::PointIndex;
using ordinate::Scene;
using ordinate::mesh::StructuredGrid;
using ordinate::rays::RayEnd;
using ordinate::rays::RaySegment;
using ordinate::rays::RayTracer;

constexpr std::array<FaceKind, 6> kVacuum{FaceKind::vacuum, FaceKind::vacuum, FaceKind::vacuum,
                                          FaceKind::vacuum, FaceKind::vacuum, FaceKind::vacuum};

/// A scene whose index is `eta` (an expression or a number) in `shape` (everywhere
/// when none is given), on [lower, upper]^3.
Scene scene_with_index(const std::string& eta, double lower, double upper,
                       ordinate::ShapeKind shape = ordinate::ShapeKind::everywhere) {
  Scene s;
  s.dimension = 3;
  s.lower = {lower, lower, lower};
  s.upper = {upper, upper, upper};
  ordinate::RegionSpec r;
  r.shape.kind = shape;
  r.shape.center = glm::dvec3(0.0);
  r.shape.radius = 1.0;
  ordinate::FieldSpec f;
  f.origin = "test";
  std::size_t used = 0;
  try {
    f.constant = std::stod(eta, &used);
  } catch (...) {
  }
  if (used != eta.size()) f.expression = eta;
  r.eta = f;
  s.regions.push_back(r);
  return s;
}

StructuredGrid cube(double lower, double upper, std::size_t n) {
  return StructuredGrid(3, {n, n, n}, {lower, lower, lower}, {upper, upper, upper});
}

const auto keep_going = [](const RaySegment&) { return true; };

TEST(RayPath, UniformIndexGivesStraightLinesAndExactCellLengths) {
  const Scene s = scene_with_index("1.5", 0.0, 1.0);
  const PointIndex index(s, 1.0);
  ASSERT_TRUE(index.uniform());
  const StructuredGrid grid = cube(0.0, 1.0, 7);
  const RayTracer tracer(grid, index, kVacuum);
  const glm::dvec3 start(0.1, 0.2, 0.05), dir = glm::normalize(glm::dvec3(3.0, 1.0, 2.0));
  double total = 0.0;
  std::size_t pieces = 0;
  const RayEnd end = tracer.trace(start, dir, [&](const RaySegment& seg) {
    total += seg.length;
    ++pieces;
    return true;
  });
  ASSERT_EQ(end.kind, RayEnd::Kind::face);
  EXPECT_EQ(end.face, 1);  // xmax: (1 - 0.1) / 3 is the smallest distance per unit
  const double t = (1.0 - 0.1) / dir.x;
  EXPECT_NEAR(total, t, 1e-12);
  EXPECT_NEAR(glm::length(end.position - (start + t * dir)), 0.0, 1e-12);
  // One piece per cell crossed: faces crossed along each axis, plus the first cell.
  const glm::dvec3 e = start + t * dir;
  const std::size_t crossed = static_cast<std::size_t>(
      std::floor(e.y * 7) - std::floor(0.2 * 7) + std::floor(e.z * 7) - std::floor(0.05 * 7) +
      std::floor(0.999999 * 7) - std::floor(0.1 * 7));
  EXPECT_EQ(pieces, crossed + 1);
}

TEST(RayPath, ParabolicIndexGivesHarmonicRays) {
  // eta^2 = eta0^2 - a^2 y^2: in the optical parameter tau (ds = eta dtau) y'' = -a^2 y,
  // x'' = 0, so y(x) = (eta0 sin(theta0) / a) sin(a x / (eta0 cos(theta0))).
  const double eta0 = 1.5, a = 1.2, theta0 = 0.3;
  const Scene s = scene_with_index("sqrt(2.25 - 1.44 * y^2)", -1.0, 4.0);
  const PointIndex index(s, 1.0);
  const StructuredGrid grid = cube(-1.0, 4.0, 10);
  const RayTracer tracer(grid, index, kVacuum);
  const auto [r, d] =
      tracer.follow({0.0, 0.0, 0.0}, {std::cos(theta0), std::sin(theta0), 0.0}, 3.5);
  const double amplitude = eta0 * std::sin(theta0) / a, k = a / (eta0 * std::cos(theta0));
  EXPECT_GT(r.x, 3.0);
  EXPECT_NEAR(r.y, amplitude * std::sin(k * r.x), 1e-7);
  EXPECT_NEAR(r.z, 0.0, 1e-12);
  // Snell: eta cos(theta) is kept along the ray.
  EXPECT_NEAR(index.eta(r) * d.x, eta0 * std::cos(theta0), 1e-7);
}

TEST(RayPath, LuneburgLensFocusesParallelRaysOnItsRim) {
  // eta = sqrt(2 - r^2) in the unit sphere, 1 outside: every ray entering parallel to x
  // leaves at (1, 0, 0), the domain's face, whatever its height b.
  const Scene s =
      scene_with_index("sqrt(2 - x^2 - y^2 - z^2)", -1.0, 1.0, ordinate::ShapeKind::sphere);
  const PointIndex index(s, 1.0);
  const StructuredGrid grid = cube(-1.0, 1.0, 16);
  const RayTracer tracer(grid, index, kVacuum);
  for (double b : {0.1, 0.4, 0.7, 0.95}) {
    const RayEnd end = tracer.trace({-1.0, b, 0.0}, {1.0, 0.0, 0.0}, keep_going);
    ASSERT_EQ(end.kind, RayEnd::Kind::face) << "b = " << b;
    EXPECT_EQ(end.face, 1) << "b = " << b;
    EXPECT_NEAR(end.position.y, 0.0, 2e-6) << "b = " << b;
    EXPECT_NEAR(end.position.z, 0.0, 1e-9) << "b = " << b;
  }
}

TEST(RayPath, LinearIndexGivesCatenaries) {
  // eta = a + b y, launched along x at y0: eta cos(theta) = C = eta(y0) gives
  // y(x) = (C cosh(b x / C) - a) / b.
  const double a = 1.0, b = 0.8, y0 = 0.25;
  const Scene s = scene_with_index("1 + 0.8 * y", 0.0, 2.0);
  const PointIndex index(s, 1.0);
  const StructuredGrid grid = cube(0.0, 2.0, 8);
  const RayTracer tracer(grid, index, kVacuum);
  const auto [r, d] = tracer.follow({0.0, y0, 1.0}, {1.0, 0.0, 0.0}, 1.5);
  const double C = a + b * y0;
  EXPECT_GT(r.x, 1.0);
  EXPECT_NEAR(r.y, (C * std::cosh(b * r.x / C) - a) / b, 1e-7);
  EXPECT_NEAR(index.eta(r) * d.x, C, 1e-7);
}

TEST(RayPath, AnIndexJumpRefractsBySnellsLawOrReflectsTotally) {
  // A glass box (eta 1.5) filling y > 0.5 of the unit cube, air below.
  Scene s = scene_with_index("1.5", 0.0, 1.0, ordinate::ShapeKind::box);
  s.regions[0].shape.lower = {-1.0, 0.5, -1.0};
  s.regions[0].shape.upper = {2.0, 2.0, 2.0};
  const PointIndex index(s, 1.0);
  ASSERT_FALSE(index.uniform());
  const StructuredGrid grid = cube(0.0, 1.0, 8);
  const RayTracer tracer(grid, index, kVacuum);
  // Air to glass at 50 degrees from the normal: sin(t) = sin(50) / 1.5.
  const double incidence = 50.0 * std::numbers::pi / 180.0;
  const RayEnd in =
      tracer.trace({0.1, 0.2, 0.5}, {std::sin(incidence), std::cos(incidence), 0.0}, keep_going);
  ASSERT_EQ(in.kind, RayEnd::Kind::face);
  EXPECT_NEAR(in.direction.x, std::sin(incidence) / 1.5, 1e-6);
  // Glass to air at 50 degrees (past the critical 41.8): reflected back into the glass.
  const RayEnd back =
      tracer.trace({0.1, 0.9, 0.5}, {std::sin(incidence), -std::cos(incidence), 0.0}, keep_going);
  ASSERT_EQ(back.kind, RayEnd::Kind::face);
  EXPECT_GT(back.direction.y, 0.0);
  EXPECT_NEAR(back.direction.x, std::sin(incidence), 1e-6);
  EXPECT_GT(back.position.y, 0.5);
}

TEST(RayPath, CurvedCellLengthsAddUpToTheArcAndReflectiveFacesMirror) {
  const Scene s = scene_with_index("1 + 0.5 * exp(-((x - 0.5)^2 + (y - 0.5)^2) / 0.05)", 0.0, 1.0);
  const PointIndex index(s, 1.0);
  const StructuredGrid grid = cube(0.0, 1.0, 12);
  std::array<FaceKind, 6> faces = kVacuum;
  faces[0] = FaceKind::reflective;  // xmin
  const RayTracer tracer(grid, index, faces);
  double total = 0.0;
  const RayEnd end = tracer.trace({0.6, 0.3, 0.5}, {-1.0, 0.2, 0.0}, [&](const RaySegment& seg) {
    EXPECT_GT(seg.length, 0.0);
    EXPECT_LT(seg.cell, grid.cell_count());
    total += seg.length;
    return true;
  });
  ASSERT_EQ(end.kind, RayEnd::Kind::face);
  EXPECT_NE(end.face, 0);  // mirrored at xmin, it left elsewhere
  EXPECT_NEAR(total, end.length, 1e-12 * end.length);
}

}  // namespace
