#include "mesh/grid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "solver/problem/scene.hpp"

using ordinate::mesh::StructuredGrid;

TEST(StructuredGrid, UnusedAxesHaveOneUnitCell) {
  const StructuredGrid g(1, {10, 7, 7}, {0.0, 3.0, 3.0}, {5.0, 4.0, 4.0});
  EXPECT_EQ(g.cell_count(), 10u);
  EXPECT_DOUBLE_EQ(g.spacing(0), 0.5);
  EXPECT_DOUBLE_EQ(g.spacing(1), 1.0);
  EXPECT_DOUBLE_EQ(g.cell_volume(), 0.5);
  EXPECT_DOUBLE_EQ(g.face_area(0), 1.0);
}

TEST(StructuredGrid, IndexIsXFastestAndLocateFindsTheCell) {
  const StructuredGrid g(3, {4, 3, 2}, {0, 0, 0}, {4, 3, 2});
  EXPECT_EQ(g.index(1, 2, 1), (1u * 3 + 2) * 4 + 1);
  const auto ijk = g.locate({3.5, 0.2, 1.9});
  ASSERT_TRUE(ijk);
  EXPECT_EQ((*ijk)[0], 3u);
  EXPECT_EQ((*ijk)[1], 0u);
  EXPECT_EQ((*ijk)[2], 1u);
  EXPECT_FALSE(g.locate({4.1, 0, 0}));
  EXPECT_EQ(g.cell_center(0, 0, 0).x, 0.5);
}

namespace {

using ordinate::ShapeKind;
using ordinate::ShapeSpec;

TEST(ShapeShare, BoxesAreClippedExactly) {
  ShapeSpec box;
  box.kind = ShapeKind::box;
  box.lower = {0.25, -1.0, 0.0};
  box.upper = {0.75, 2.0, 0.0};
  const ShapeSpec::Share s = box.share_of_cell({0.0, 0.0, 0.0}, {1.0, 1.0, 0.0}, 2);
  EXPECT_DOUBLE_EQ(s.fraction, 0.5);
  EXPECT_DOUBLE_EQ(s.centroid.x, 0.5);
  // A box on the cell's own faces covers it wholly, exactly 1.
  box.lower = {0.0, 0.0, 0.0};
  box.upper = {1.0, 1.0, 0.0};
  EXPECT_EQ(box.share_of_cell({0.0, 0.0, 0.0}, {1.0, 1.0, 0.0}, 2).fraction, 1.0);
  EXPECT_EQ(box.share_of_cell({1.0, 0.0, 0.0}, {2.0, 1.0, 0.0}, 2).fraction, 0.0);
}

TEST(ShapeShare, DiscsSpheresAndCylindersKeepTheirVolume) {
  // Summed over a grid, the fractions give the shape's area or volume: to 1e-3 on a grid
  // whose cells the surface cuts anywhere (16 or 8 samples per axis in each cut cell).
  ShapeSpec disc;
  disc.kind = ShapeKind::sphere;
  disc.center = {0.513, 0.47, 0.0};
  disc.radius = 0.31;
  const int n = 23;
  const double h = 1.0 / n;
  double area = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      area += disc.share_of_cell({i * h, j * h, 0.0}, {(i + 1) * h, (j + 1) * h, 0.0}, 2).fraction;
  EXPECT_NEAR(area * h * h / (std::numbers::pi * 0.31 * 0.31), 1.0, 1e-3);
  // Wholly inside and wholly outside cells are exact, with the cell's centre.
  EXPECT_EQ(disc.share_of_cell({0.5, 0.45, 0.0}, {0.52, 0.47, 0.0}, 2).fraction, 1.0);
  EXPECT_EQ(disc.share_of_cell({0.0, 0.0, 0.0}, {0.05, 0.05, 0.0}, 2).fraction, 0.0);
  // The centroid of a cut cell's covered part lies inside the shape.
  const ShapeSpec::Share cut = disc.share_of_cell({0.8, 0.45, 0.0}, {0.85, 0.5, 0.0}, 2);
  ASSERT_GT(cut.fraction, 0.0);
  ASSERT_LT(cut.fraction, 1.0);
  EXPECT_TRUE(disc.contains(cut.centroid, 2));

  ShapeSpec sphere = disc;
  sphere.center = {0.5, 0.52, 0.47};
  double volume = 0.0;
  const int m = 13;
  const double k = 1.0 / m;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int l = 0; l < m; ++l)
        volume +=
            sphere.share_of_cell({i * k, j * k, l * k}, {(i + 1) * k, (j + 1) * k, (l + 1) * k}, 3)
                .fraction;
  EXPECT_NEAR(volume * k * k * k / (4.0 / 3.0 * std::numbers::pi * std::pow(0.31, 3)), 1.0, 1e-3);

  // A cylinder along z: the cell's z extent does not matter.
  ShapeSpec rod = disc;
  rod.kind = ShapeKind::cylinder;
  rod.axis = 2;
  EXPECT_DOUBLE_EQ(rod.share_of_cell({0.8, 0.45, 0.0}, {0.85, 0.5, 0.1}, 3).fraction, cut.fraction);
}

}  // namespace
