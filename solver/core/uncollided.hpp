#pragma once
// The uncollided radiation of volume sources, by ray tracing through the structured grid
// (the first-collision method, solver/core/first_collision.hpp). At a point x:
//   G_u(x) = ∫ q(y) exp(-tau(y, x)) / |x - y|^2 dy,   F_u = ∫ (...) omega,   P-moments ∫ (...)
//   omega omega,
// omega = (x - y) / |x - y|, q the isotropic emission per steradian, tau the optical depth
// of the segment: exact for the grid's piecewise-constant sigma_t (each cell crossed adds
// sigma_t times the length inside it, a walk from cell to cell).
//
// Quadrature of the source volume, chosen per target point so that its error stays
// small whatever the distance: the emitting cells are grouped into boxes of one emission
// value; a box at least 2 of its sizes away (and of optical size <= 2) gets an n^3
// Gauss-Legendre rule (n = 2 beyond 4 sizes, 3 nearer: the 1/r^2 kernel's relative error is
// about (size / 2 distance)^(2n), ~1e-4); a nearer box is split (a block of cells into
// halves, a cell into eighths, at most kMaxDepth times). The cells next to x (its cell and
// its neighbours) are integrated from x outward along a fixed set of directions, exactly
// along each, where r^2 dOmega dr = dy absorbs the singularity: q e^(-tau)(1 - e^(-sigma l)) /
// sigma per cell crossed.
//
// Isotropic walls: G_u(x) = ∫_wall L e^(-tau) |cos| / r^2 dA, on the same adaptive Gauss
// rules over rectangles of the wall (split in four where the 2- and 3-point rules differ).
//
// Reflective faces: the method of images (the medium mirrored across each reflective
// face), exact for specular reflection on a plane; at most one reflective face per axis.

#include <array>
#include <atomic>
#include <cstddef>
#include <glm/vec3.hpp>
#include <vector>

#include "mesh/grid.hpp"

namespace ordinate {

/// An isotropic wall: face (kFaceNames order) and the radiance it sends in, per bin.
struct UncollidedWall {
  int face;
  std::vector<double> radiance;
};

struct UncollidedSources {
  const mesh::StructuredGrid& grid;  // 3D
  std::size_t bins;
  const std::vector<double>& sigma_t;  // [bin][cell]
  const std::vector<double>& source;   // [bin][cell] isotropic emission per steradian
  std::array<bool, 6> mirror;          // reflective faces, in kFaceNames order
  std::vector<UncollidedWall> walls = {};
};

/// Raw uncollided moments at a point, [bin][10] in the output sweep's order:
/// 1, wx, wy, wz, wxx, wxy, wxz, wyy, wyz, wzz (each times the radiance, integrated).
class UncollidedIntegrator {
 public:
  static constexpr int kMoments = 10;
  static constexpr int kMaxDepth = 4;

  explicit UncollidedIntegrator(const UncollidedSources& sources);

  /// Adds the moments at x (inside the domain) to out[bin * kMoments + k]; `tolerance`:
  /// relative to G at x, what a box's 2- and 3-point rules may differ by before it is split.
  void add_moments_at(const glm::dvec3& x, double tolerance, double* out) const;
  /// Rays traced so far (source points joined to targets), over all threads.
  std::size_t rays() const { return rays_.load(); }
  std::size_t boxes() const { return boxes_.size(); }
  /// Optical depth per bin of the segment from y to x (y unfolded: an image point, or in
  /// the domain; x in the domain): exact for the cells' piecewise-constant sigma_t.
  void optical_depth(const glm::dvec3& y, const glm::dvec3& x, double* tau) const;

 private:
  struct Box {
    glm::dvec3 lo, hi;                // unfolded coordinates
    std::array<long, 3> first, last;  // unfolded cell index range [first, last)
    std::size_t emission;             // a cell whose q the box shares (real index)
    int depth;                        // 0: cells; > 0: a part of one cell
  };
  struct Accuracy {
    double absolute;  // of G, summed over the bins
    std::array<long, 3> near_first,
        near_last;  // x's neighbourhood, unfolded cell indices [first, last)
    bool fine;      // the finer outward direction set
  };
  void near_field(const glm::dvec3& x, const Accuracy& accuracy, double* out,
                  std::size_t& rays) const;
  /// Adds the finer of two rules to out where they agree to the tolerance (or at the last
  /// level of splitting) and says so; otherwise the caller splits.
  bool kept(const std::vector<double>& coarse, const std::vector<double>& fine,
            const Accuracy& accuracy, bool last_level, double* out) const;
  /// known_coarse: the box's 2-point rule at x when already computed.
  void integrate(const Box& box, const glm::dvec3& x, const Accuracy& accuracy, double* out,
                 std::size_t& rays, const double* known_coarse = nullptr) const;
  struct Patch {
    glm::dvec3 lo, hi;  // lo[axis] == hi[axis]: the wall's plane (unfolded)
    int axis;
    std::size_t wall;
    int depth;
  };
  static constexpr int kMaxPatchDepth = 10;
  void integrate(const Patch& patch, const glm::dvec3& x, const Accuracy& accuracy, double* out,
                 std::size_t& rays) const;
  void gauss(const Patch& patch, int n, const glm::dvec3& x, double* out) const;
  void gauss(const Box& box, int n, const glm::dvec3& x, double* out) const;
  std::size_t real_cell(long i, long j, long k) const;
  /// Blocks of cells of one emission value: from the bounding box of the emitting cells,
  /// split in halves along the longest side until each part emits uniformly (or not at all).
  std::vector<Box> uniform_boxes() const;
  void build_boxes();

  const mesh::StructuredGrid& grid_;
  std::size_t bins_;
  const std::vector<double>& sigma_t_;
  const std::vector<double>& source_;
  std::array<bool, 6> mirror_;
  std::array<long, 3> n_{};
  std::vector<Box> boxes_;  // real boxes and their images
  std::vector<UncollidedWall> walls_;
  std::vector<Patch> patches_;  // each wall and its images
  std::vector<glm::dvec3> directions_,
      fine_directions_;  // outward sets (near field), weights sum to 4 pi
  std::vector<double> direction_weights_, fine_direction_weights_;
  std::array<std::vector<double>, 4> gauss_nodes_, gauss_weights_;  // n = 2, 3 on [0, 1]
  mutable std::atomic<std::size_t> rays_{0};
};

}  // namespace ordinate
