#pragma once
// Curved rays through a graded index: the ray equation d/ds (eta dr/ds) = grad eta as a
// first-order system for q = (r, p = eta dr/ds), s the arc length:
//   dr/ds = p / |p|,   dp/ds = grad eta,   |p| = eta,
// integrated with the embedded Dormand–Prince 5(4) pair and error control. The error of
// a step is the largest of its position error (against tolerance x the domain's extent),
// its direction error and its defect of the invariant |p| = eta(r) (against tolerance):
// the last catches a step that jumps over a thin steep layer (a region's index jump,
// PointIndex), which its stages may all miss; halving homes in on the layer, and crossing
// it keeps the tangential part of p: Snell's law, total reflection included. After every
// accepted step p is rescaled to |p| = eta(r). Where the index is uniform, every stage's
// gradient is zero and each step is an exact straight segment.
//
// Cells: a step is at most kStepPerCell of the smallest cell, so that it crosses few
// faces; where it does, the crossings are found on the step's cubic Hermite
// interpolant (r and dr/ds at both ends: fourth-order accurate) by bisection, so that
// the length inside each cell is right to the integrator's tolerance. Domain faces: a
// reflective face mirrors the ray (specular), a periodic one wraps it, any other ends
// it there. Axes beyond the grid's dimension have no faces (the medium is uniform
// along them).

#include <array>
#include <cstddef>
#include <functional>
#include <glm/vec3.hpp>

#include "mesh/grid.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate::rays {

/// A piece of a ray inside one cell.
struct RaySegment {
  std::size_t cell;
  double length;
  glm::dvec3 direction{0.0};  // unit chord from where the ray enters the cell to where it leaves
};

/// How a ray ended.
struct RayEnd {
  enum class Kind { face, stopped, too_long } kind = Kind::too_long;
  int face = -1;             // kFaceNames order, when it left through a face
  glm::dvec3 position{0.0};  // where it ended
  glm::dvec3 direction{0.0};
  double length = 0.0;    // arc length travelled
  std::size_t steps = 0;  // accepted integrator steps
};

struct RayOptions {
  double tolerance = 1e-8;  // relative: position against the domain's extent, direction
  double max_length = 0.0;  // 0: 1000 times the domain's extent
};

class RayTracer {
 public:
  static constexpr double kStepPerCell = 0.5;

  /// `faces`: each domain face's kind (reflective and periodic faces turn rays).
  RayTracer(const mesh::StructuredGrid& grid, const PointIndex& index,
            const std::array<FaceKind, 6>& faces, RayOptions options = {});

  /// Follows the ray from `start` (inside the domain, or on its boundary) in direction
  /// `direction` (any length), handing each cell's piece to `visit` in order; `visit`
  /// returns false to stop the ray there.
  RayEnd trace(const glm::dvec3& start, const glm::dvec3& direction,
               const std::function<bool(const RaySegment&)>& visit) const;

  /// The ray's position and direction after arc length `length` without cells or faces
  /// (the integrator alone, for tests against closed forms).
  std::pair<glm::dvec3, glm::dvec3> follow(const glm::dvec3& start, const glm::dvec3& direction,
                                           double length) const;

 private:
  struct State {
    glm::dvec3 r, p;
  };
  struct Step;
  /// One accepted step of at most h from `s`: the new state, its length, and the next h.
  Step step(const State& s, double h) const;
  /// step(), and where it crosses an index jump, the step up to the jump with the ray
  /// refracted (or totally reflected) there.
  Step advance(const State& s, double h) const;
  /// An index jump: |p| off eta at a step's end by more than this, relative.
  static constexpr double kJump = 1e-6;
  State derivative(const State& s) const;
  bool inside(const glm::dvec3& r, int axis) const;
  /// Coordinate of the face before cell i along axis a.
  double face_plane(int a, long i) const {
    return grid_.lower(a) + static_cast<double>(i) * grid_.spacing(a);
  }
  /// The cell (per axis) a ray at r moving along p starts in.
  std::array<long, 3> start_cell(const glm::dvec3& r, const glm::dvec3& p) const;
  /// At domain face `face`: r put on it, and mirrored (reflective) or wrapped (periodic,
  /// `cell` too); false where the ray ends there.
  bool turn_at_face(int face, glm::dvec3& r, glm::dvec3& t, std::array<long, 3>& cell) const;

  const mesh::StructuredGrid& grid_;
  const PointIndex& index_;
  std::array<FaceKind, 6> faces_;
  RayOptions options_;
  double extent_ = 1.0, max_step_ = 1.0;
};

}  // namespace ordinate::rays
