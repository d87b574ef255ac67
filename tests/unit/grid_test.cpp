#include "mesh/grid.hpp"

#include <gtest/gtest.h>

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
