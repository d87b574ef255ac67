#include "solver/core/scene.hpp"

namespace ordinate {

bool ShapeSpec::contains(const glm::dvec3& p, int dimension) const {
  switch (kind) {
    case ShapeKind::everywhere: return true;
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
