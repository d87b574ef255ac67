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

}  // namespace ordinate
