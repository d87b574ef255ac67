#include "solver/rays/ray_path.hpp"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>

namespace ordinate::rays {

namespace {

// Dormand & Prince (1980), RK5(4)7M: stages c, a, the fifth-order weights b (the last
// stage's row, so the pair is first-same-as-last) and e = b - b*, the error weights.
constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                 a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                 b6 = 11.0 / 84;
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;

/// The cubic Hermite interpolant of one step: r(lambda), lambda in [0, 1], from both
/// ends' positions and unit tangents dr/ds over a step of length h.
struct Hermite {
  glm::dvec3 r0, m0, r1, m1;  // m = h dr/ds
  glm::dvec3 at(double t) const {
    const double t2 = t * t, t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * r0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * r1 +
           (t3 - t2) * m1;
  }
  glm::dvec3 tangent(double t) const {
    const double t2 = t * t;
    return (6 * t2 - 6 * t) * r0 + (3 * t2 - 4 * t + 1) * m0 + (-6 * t2 + 6 * t) * r1 +
           (3 * t2 - 2 * t) * m1;
  }
};

/// The parameter in (lo, hi] where coordinate `axis` of the interpolant reaches `plane`,
/// given that it is on opposite sides at lo and hi (bisection to round-off of a step).
double crossing(const Hermite& path, int axis, double plane, double lo, double hi) {
  const double side = path.at(lo)[axis] - plane;
  for (int it = 0; it < 60 && hi - lo > 1e-15; ++it) {
    const double mid = 0.5 * (lo + hi);
    if ((path.at(mid)[axis] - plane) * side > 0.0)
      lo = mid;
    else
      hi = mid;
  }
  return hi;
}

}  // namespace

struct RayTracer::Step {
  State next;     // where the next step starts (refracted or reflected at a jump)
  State end;      // the step's own end, before any jump: its path's far end
  double length;  // arc length
  double next_h;
  double mismatch = 0.0;  // |p| - eta at the end before rescaling: an index jump crossed
};

RayTracer::RayTracer(const mesh::StructuredGrid& grid, const PointIndex& index,
                     const std::array<FaceKind, 6>& faces, RayOptions options)
    : grid_(grid), index_(index), faces_(faces), options_(options) {
  double extent = 0.0, smallest = 0.0;
  for (int a = 0; a < grid.dimension(); ++a) {
    extent = std::max(extent, grid.upper(a) - grid.lower(a));
    smallest = a == 0 ? grid.spacing(a) : std::min(smallest, grid.spacing(a));
  }
  extent_ = extent;
  max_step_ = kStepPerCell * smallest;
  if (options_.max_length <= 0.0) options_.max_length = 1000.0 * extent;
}

// dr/ds = p / |p| rather than p / eta (the same along an exact ray, |p| = eta): the
// stages then see an index jump only through |p| at the step's end, not as a change of
// speed that the error control would refuse ever closer to the jump.
RayTracer::State RayTracer::derivative(const State& s) const {
  return {s.p / glm::length(s.p), index_.gradient(s.r)};
}

RayTracer::Step RayTracer::step(const State& s, double h) const {
  const auto add = [](const State& y, double w, const State& k) {
    return State{y.r + w * k.r, y.p + w * k.p};
  };
  const auto combine = [](const State& y, double length, std::initializer_list<double> w,
                          std::initializer_list<const State*> k) {
    State out = y;
    auto wi = w.begin();
    for (const State* ki : k) {
      out.r += length * *wi * ki->r;
      out.p += length * *wi * ki->p;
      ++wi;
    }
    return out;
  };
  const State k1 = derivative(s);
  const double floor = 1e-14 * extent_;
  for (;;) {
    const State k2 = derivative(add(s, h * a21, k1));
    const State k3 = derivative(combine(s, h, {a31, a32}, {&k1, &k2}));
    const State k4 = derivative(combine(s, h, {a41, a42, a43}, {&k1, &k2, &k3}));
    const State k5 = derivative(combine(s, h, {a51, a52, a53, a54}, {&k1, &k2, &k3, &k4}));
    const State k6 =
        derivative(combine(s, h, {a61, a62, a63, a64, a65}, {&k1, &k2, &k3, &k4, &k5}));
    const State y = combine(s, h, {b1, b3, b4, b5, b6}, {&k1, &k3, &k4, &k5, &k6});
    const State k7 = derivative(y);
    const State err = combine(State{glm::dvec3(0.0), glm::dvec3(0.0)}, h, {e1, e3, e4, e5, e6, e7},
                              {&k1, &k3, &k4, &k5, &k6, &k7});
    const double eta = index_.eta(y.r), tol = options_.tolerance;
    const double error =
        std::max(glm::length(err.r) / (tol * extent_), glm::length(err.p) / (tol * eta));
    const double grow = error > 0.0 ? 0.9 * std::pow(error, -0.2) : 5.0;
    if (error <= 1.0 || h <= floor) {
      State next = y;
      next.p *= eta / glm::length(y.p);  // |p| = eta
      return {next, next, h, std::min(h * std::clamp(grow, 0.2, 5.0), max_step_),
              glm::length(y.p) - eta};
    }
    h = std::max(h * std::clamp(grow, 0.1, 0.5), floor);
  }
}

RayTracer::Step RayTracer::advance(const State& s, double h) const {
  Step st = step(s, h);
  const double eta_start = glm::length(s.p);
  if (!(std::abs(st.mismatch) > kJump * eta_start)) return st;
  // An index jump inside the step: where along it, by bisection on whether eta there is
  // the smooth one integrated from the start (linear in between) or off by the jump.
  const glm::dvec3 t0 = s.p / eta_start, t1 = st.end.p / glm::length(st.end.p);
  const Hermite path{s.r, st.length * t0, st.end.r, st.length * t1};
  const double eta_end = glm::length(st.end.p), jump = st.mismatch;
  double lo = 0.0, hi = 1.0;
  while (hi - lo > 1e-12) {
    const double mid = 0.5 * (lo + hi);
    const double smooth = eta_start + mid * (eta_end + jump - eta_start);
    if (std::abs(index_.eta(path.at(mid)) - smooth) > 0.5 * std::abs(jump))
      hi = mid;
    else
      lo = mid;
  }
  // The smooth step up to the jump (shorter if the error control wants it so: the jump
  // is then found again by the next step).
  Step to = step(s, lo * st.length);
  if (to.length < lo * st.length) return to;
  // Snell across the jump, with the normal from eta's differences across it.
  const glm::dvec3 near = to.end.r, far = path.at(hi);
  glm::dvec3 normal(0.0);
  const double delta = 1e-9 * extent_;
  for (int a = 0; a < grid_.dimension(); ++a) {
    glm::dvec3 up = far, down = far;
    up[a] += delta;
    down[a] -= delta;
    normal[a] = index_.eta(up) - index_.eta(down);
  }
  const glm::dvec3 p = to.end.p;
  if (glm::length(normal) == 0.0) return to;  // no direction to the jump: carried on smoothly
  normal = glm::normalize(normal);
  const double pn = glm::dot(p, normal), eta_far = index_.eta(far);
  const glm::dvec3 pt = p - pn * normal;
  const double squared = eta_far * eta_far - glm::dot(pt, pt);
  to.next_h = std::max(to.next_h, 0.5 * max_step_);
  if (squared >= 0.0) {
    to.next = State{far, pt + std::copysign(std::sqrt(squared), pn) * normal};
  } else {
    to.next = State{near, pt - pn * normal};  // total reflection, back into the near side
  }
  return to;
}

bool RayTracer::inside(const glm::dvec3& r, int axis) const {
  return r[axis] >= grid_.lower(axis) && r[axis] <= grid_.upper(axis);
}

std::pair<glm::dvec3, glm::dvec3> RayTracer::follow(const glm::dvec3& start,
                                                    const glm::dvec3& direction,
                                                    double length) const {
  State s{start, index_.eta(start) * glm::normalize(direction)};
  double travelled = 0.0, h = max_step_;
  while (travelled < length) {
    const Step st = advance(s, std::min(h, length - travelled));
    s = st.next;
    travelled += st.length;
    h = st.next_h;
  }
  return {s.r, s.p / glm::length(s.p)};
}

std::array<long, 3> RayTracer::start_cell(const glm::dvec3& r, const glm::dvec3& p) const {
  // Per axis; a point on a face belongs to the cell the ray moves into.
  std::array<long, 3> cell{0, 0, 0};
  for (int a = 0; a < grid_.dimension(); ++a) {
    const double x = (r[a] - grid_.lower(a)) / grid_.spacing(a);
    long i = static_cast<long>(std::floor(x));
    if (x == std::floor(x) && p[a] < 0.0) --i;
    cell[static_cast<std::size_t>(a)] = std::clamp(i, 0L, static_cast<long>(grid_.cells(a)) - 1);
  }
  return cell;
}

bool RayTracer::turn_at_face(int face, glm::dvec3& r, glm::dvec3& t,
                             std::array<long, 3>& cell) const {
  const int a = face / 2;
  const bool up = face % 2 == 1;
  r[a] = up ? grid_.upper(a) : grid_.lower(a);
  const FaceKind kind = faces_[static_cast<std::size_t>(face)];
  if (kind == FaceKind::reflective) {
    t[a] = -t[a];
    return true;
  }
  if (kind == FaceKind::periodic) {
    r[a] = up ? grid_.lower(a) : grid_.upper(a);
    cell[static_cast<std::size_t>(a)] = up ? 0 : static_cast<long>(grid_.cells(a)) - 1;
    return true;
  }
  return false;
}

RayEnd RayTracer::trace(const glm::dvec3& start, const glm::dvec3& direction,
                        const std::function<bool(const RaySegment&)>& visit) const {
  const int dim = grid_.dimension();
  RayEnd end;
  State s{start, index_.eta(start) * glm::normalize(direction)};
  std::array<long, 3> cell = start_cell(s.r, s.p);
  const auto n = [&](int a) { return static_cast<long>(grid_.cells(a)); };
  const auto index = [&] {
    return grid_.index(static_cast<std::size_t>(cell[0]), static_cast<std::size_t>(cell[1]),
                       static_cast<std::size_t>(cell[2]));
  };
  // Pieces in one cell from consecutive steps are handed over as one, with the chord
  // from the first piece's start to the last one's end.
  RaySegment pending{index(), 0.0};
  glm::dvec3 piece_from = s.r, piece_to = s.r;
  const auto hand_over = [&] {
    const glm::dvec3 chord = piece_to - piece_from;
    pending.direction = glm::length(chord) > 0.0 ? glm::normalize(chord) : glm::normalize(s.p);
    return visit(pending);
  };
  const auto add = [&](double length, const glm::dvec3& from, const glm::dvec3& to) {
    if (index() != pending.cell) {
      const bool go_on = pending.length <= 0.0 || hand_over();
      pending = {index(), 0.0};
      piece_from = from;
      if (!go_on) return false;
    }
    pending.length += length;
    piece_to = to;
    return true;
  };
  const auto finish = [&](RayEnd::Kind kind) {
    if (kind != RayEnd::Kind::stopped && pending.length > 0.0) hand_over();
    end.kind = kind;
    return end;
  };
  double h = max_step_;
  while (end.length < options_.max_length) {
    const Step st = advance(s, std::min(h, options_.max_length - end.length));
    ++end.steps;
    const Hermite path{s.r, st.length * (s.p / glm::length(s.p)), st.end.r,
                       st.length * (st.end.p / glm::length(st.end.p))};
    // Where the step leaves the domain, if it does: the earliest face crossed.
    double until = 1.0;
    int leaves = -1;
    for (int a = 0; a < dim; ++a) {
      if (inside(st.end.r, a)) continue;
      const bool up = st.end.r[a] > grid_.upper(a);
      const double t = crossing(path, a, up ? grid_.upper(a) : grid_.lower(a), 0.0, 1.0);
      if (leaves < 0 || t < until) until = t, leaves = 2 * a + (up ? 1 : 0);
    }
    // The cells along [0, until]: each crossing of a face of the current cell, earliest first.
    double at = 0.0;
    for (;;) {
      const glm::dvec3 r_end = path.at(until);
      double first = until;
      int axis = -1;
      long to = 0;
      for (int a = 0; a < dim; ++a) {
        const long i = cell[static_cast<std::size_t>(a)];
        const double lo = face_plane(a, i), hi = face_plane(a, i + 1);
        if (r_end[a] >= lo && r_end[a] <= hi) continue;
        const bool up = r_end[a] > hi;
        if ((up && i + 1 >= n(a)) || (!up && i == 0)) continue;  // a domain face: above
        const double t = crossing(path, a, up ? hi : lo, at, until);
        if (t < first) first = t, axis = a, to = up ? i + 1 : i - 1;
      }
      if (!add((first - at) * st.length, path.at(at), path.at(first))) {
        end.position = path.at(at);
        end.direction = glm::normalize(path.tangent(at));
        end.length += at * st.length;
        return finish(RayEnd::Kind::stopped);
      }
      at = first;
      if (axis < 0) break;
      cell[static_cast<std::size_t>(axis)] = to;
    }
    end.length += until * st.length;
    if (leaves < 0) {
      s = st.next;
      h = st.next_h;
      continue;
    }
    // On a domain face: mirror, wrap or end.
    glm::dvec3 r = path.at(until), t = glm::normalize(path.tangent(until));
    if (!turn_at_face(leaves, r, t, cell)) {
      end.face = leaves;
      end.position = r;
      end.direction = t;
      return finish(RayEnd::Kind::face);
    }
    s = State{r, index_.eta(r) * t};
    h = st.next_h;
  }
  end.position = s.r;
  end.direction = glm::normalize(s.p);
  return finish(RayEnd::Kind::too_long);
}

}  // namespace ordinate::rays
