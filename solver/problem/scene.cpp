#include "solver/problem/scene.hpp"

#include <algorithm>
#include <cmath>

namespace ordinate {

double SampledField::at(const glm::dvec3& p) const {
  std::size_t lo[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    const double s = count[a] > 1 ? (p[a] - first[a]) / spacing[a] : 0.0;
    const double clamped = std::clamp(s, 0.0, static_cast<double>(count[a] - 1));
    if (!trilinear) {
      lo[a] = static_cast<std::size_t>(std::llround(clamped));
      t[a] = 0.0;
      continue;
    }
    lo[a] = std::min(static_cast<std::size_t>(clamped), count[a] > 1 ? count[a] - 2 : 0);
    t[a] = count[a] > 1 ? clamped - static_cast<double>(lo[a]) : 0.0;
  }
  double v = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    double w = 1.0;
    std::size_t idx[3];
    for (int a = 0; a < 3; ++a) {
      const int bit = (corner >> a) & 1;
      w *= bit ? t[a] : 1.0 - t[a];
      idx[a] = std::min(lo[a] + bit, count[a] - 1);
    }
    if (w != 0.0) v += w * values[(idx[2] * count[1] + idx[1]) * count[0] + idx[0]];
  }
  return v;
}

bool ShapeSpec::contains(const glm::dvec3& p, int dimension) const {
  switch (kind) {
    case ShapeKind::everywhere:
      return true;
    case ShapeKind::box:
      for (int a = 0; a < dimension; ++a)
        if (p[a] < lower[a] || p[a] > upper[a]) return false;
      return true;
    case ShapeKind::sphere: {
      double r2 = 0.0;
      for (int a = 0; a < dimension; ++a) r2 += (p[a] - center[a]) * (p[a] - center[a]);
      return r2 <= radius * radius;
    }
    case ShapeKind::cylinder: {
      double r2 = 0.0;
      for (int a = 0; a < dimension; ++a)
        if (a != axis) r2 += (p[a] - center[a]) * (p[a] - center[a]);
      return r2 <= radius * radius;
    }
  }
  return false;
}

ShapeSpec::Share ShapeSpec::share_of_cell(const glm::dvec3& lo, const glm::dvec3& hi,
                                          int dimension) const {
  const glm::dvec3 mid = 0.5 * (lo + hi);
  switch (kind) {
    case ShapeKind::everywhere:
      return {1.0, mid};
    case ShapeKind::box: {
      double fraction = 1.0;
      glm::dvec3 centroid = mid;
      for (int a = 0; a < dimension; ++a) {
        const double from = std::max(lo[a], lower[a]), to = std::min(hi[a], upper[a]);
        if (!(to > from)) return {0.0, mid};
        fraction *= (to - from) / (hi[a] - lo[a]);
        centroid[a] = 0.5 * (from + to);
      }
      // Faces that coincide with cell faces give 1 exactly: a box on the grid's lines
      // covers its cells as wholly as the cell centres said.
      // and rounding at a face on a grid line gives neither a sliver nor a gap.
      if (fraction > 1.0 - 1e-9) return {1.0, mid};
      if (fraction < 1e-9) return {0.0, mid};
      return {fraction, centroid};
    }
    case ShapeKind::sphere:
    case ShapeKind::cylinder: {
      bool active[3] = {false, false, false};
      double nearest = 0.0, farthest = 0.0;
      for (int a = 0; a < dimension; ++a) {
        if (kind == ShapeKind::cylinder && a == axis) continue;
        active[a] = true;
        const double below = lo[a] - center[a], above = hi[a] - center[a];
        const double near = below > 0.0 ? below : above < 0.0 ? above : 0.0;
        nearest += near * near;
        farthest += std::max(below * below, above * above);
      }
      const double r2 = radius * radius;
      if (farthest <= r2) return {1.0, mid};
      if (nearest > r2) return {0.0, mid};
      int axes = 0;
      for (bool a : active) axes += a;
      const int n = axes == 3 ? 8 : 16;
      int count[3];
      for (int a = 0; a < 3; ++a) count[a] = active[a] ? n : 1;
      std::size_t inside = 0, total = 0;
      glm::dvec3 sum{0.0};
      for (int k = 0; k < count[2]; ++k)
        for (int j = 0; j < count[1]; ++j)
          for (int i = 0; i < count[0]; ++i) {
            const int at[3] = {i, j, k};
            glm::dvec3 p = mid;
            for (int a = 0; a < 3; ++a)
              if (active[a]) p[a] = lo[a] + (at[a] + 0.5) / n * (hi[a] - lo[a]);
            ++total;
            if (contains(p, dimension)) ++inside, sum += p;
          }
      if (inside == 0) return {0.0, mid};
      if (inside == total) return {1.0, mid};
      return {static_cast<double>(inside) / static_cast<double>(total),
              sum / static_cast<double>(inside)};
    }
  }
  return {0.0, mid};
}

}  // namespace ordinate
