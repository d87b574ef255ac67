#include "solver/rays/beam_deposition.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "solver/problem/interruption.hpp"
#include "solver/rays/ray_path.hpp"

namespace ordinate::rays {

namespace {

/// One ray of a beam: where it starts and the power it carries per unit of the beam's flux.
struct BeamRay {
  std::size_t beam;
  glm::dvec3 start;
  double area;
};

/// The beam's rays with k patches per resolved axis of each lit face cell.
std::vector<BeamRay> rays_of(const mesh::StructuredGrid& grid, const CollimatedBeam& beam,
                             std::size_t index, int k) {
  const int a = beam.face / 2, dim = grid.dimension();
  const int t1 = (a + 1) % 3, t2 = (a + 2) % 3;
  // Per tangential axis: its intervals (face cells clipped to the window), k patches each.
  const auto intervals = [&](int t) {
    std::vector<std::pair<double, double>> out;
    if (t >= dim) {  // unresolved: the whole extent, one patch
      out.push_back({grid.lower(t), grid.upper(t)});
      return out;
    }
    double lo_w = grid.lower(t), hi_w = grid.upper(t);
    if (beam.window)
      lo_w = std::max(lo_w, beam.window->first[t]), hi_w = std::min(hi_w, beam.window->second[t]);
    for (std::size_t c = 0; c < grid.cells(t); ++c) {
      const double lo = std::max(lo_w, grid.lower(t) + static_cast<double>(c) * grid.spacing(t)),
                   hi =
                       std::min(hi_w, grid.lower(t) + static_cast<double>(c + 1) * grid.spacing(t));
      if (hi > lo)
        for (int s = 0; s < k; ++s)
          out.push_back({lo + s * (hi - lo) / k, lo + (s + 1) * (hi - lo) / k});
    }
    return out;
  };
  const auto first = intervals(t1), second = intervals(t2);
  std::vector<BeamRay> rays;
  rays.reserve(first.size() * second.size());
  for (const auto& [lo2, hi2] : second)
    for (const auto& [lo1, hi1] : first) {
      glm::dvec3 x;
      x[a] = beam.face % 2 == 0 ? grid.lower(a) : grid.upper(a);
      x[t1] = 0.5 * (lo1 + hi1);
      x[t2] = 0.5 * (lo2 + hi2);
      rays.push_back({index, x, (hi1 - lo1) * (hi2 - lo2)});
    }
  return rays;
}

}  // namespace

BeamDeposition::BeamDeposition(const Scene& scene, const mesh::StructuredGrid& grid,
                               const MaterialFields& m, std::vector<CollimatedBeam> beams,
                               double tolerance)
    : scene_(scene),
      index_scene_(scene),
      grid_(grid),
      materials_(m),
      beams_(std::move(beams)),
      tolerance_(tolerance) {
  if (scene.refraction_forced_off)
    for (RegionSpec& r : index_scene_.regions) r.eta.reset();
  sigma_t_.resize(m.sigma_a.size());
  for (std::size_t i = 0; i < sigma_t_.size(); ++i) sigma_t_[i] = m.sigma_a[i] + m.sigma_s[i];
}

double BeamDeposition::inflow(int face, std::size_t bin) const {
  double total = 0.0;
  for (std::size_t b = 0; b < beams_.size(); ++b)
    if (beams_[b].face == face)
      for (const BeamRay& r : rays_of(grid_, beams_[b], b, 1))
        total += beams_[b].flux[bin] * r.area;
  return total;
}

std::size_t BeamDeposition::ray_count(int k) const {
  std::size_t n = 0;
  for (std::size_t b = 0; b < beams_.size(); ++b) n += rays_of(grid_, beams_[b], b, k).size();
  return n;
}

BeamDeposition::Deposit BeamDeposition::deposit(int k, int threads) const {
  const std::size_t nb = materials_.bins, nc = grid_.cell_count();
  std::vector<BeamRay> rays;
  for (std::size_t b = 0; b < beams_.size(); ++b) {
    const auto more = rays_of(grid_, beams_[b], b, k);
    rays.insert(rays.end(), more.begin(), more.end());
  }
  std::array<FaceKind, 6> faces{};
  for (std::size_t f = 0; f < 6; ++f) faces[f] = scene_.boundaries[f].kind;
  const std::size_t paths = materials_.dispersive() ? nb : 1;
  const double volume = grid_.cell_volume();
  Deposit out;
  out.moments.assign(nb * nc * kMoments, 0.0);
  for (auto& f : out.outflow) f.assign(nb, 0.0);
  // Each thread's deposit kept apart and added in thread order afterwards, the rays dealt
  // round-robin in small chunks (balanced enough, and the same rays per thread every
  // run): a run repeats bit for bit, which a dynamic schedule and a critical sum lose.
  struct Partial {
    std::vector<double> moments;
    std::array<std::vector<double>, 6> outflow;
  };
  std::vector<Partial> partial(static_cast<std::size_t>(std::max(threads, 1)));
#pragma omp parallel num_threads(threads)
  {
    std::vector<std::unique_ptr<PointIndex>> index;
    std::vector<std::unique_ptr<RayTracer>> tracer;
    for (std::size_t p = 0; p < paths; ++p) {
      index.push_back(std::make_unique<PointIndex>(
          index_scene_, 0.5 * (scene_.frequency_edges[p] + scene_.frequency_edges[p + 1])));
      tracer.push_back(std::make_unique<RayTracer>(grid_, *index.back(), faces));
    }
    Partial& mine = partial[static_cast<std::size_t>(omp_get_thread_num())];
    std::vector<double>& moments = mine.moments;
    std::array<std::vector<double>, 6>& outflow = mine.outflow;
    moments.assign(nb * nc * kMoments, 0.0);
    for (auto& f : outflow) f.assign(nb, 0.0);
    std::vector<double> power(nb);
#pragma omp for schedule(static, 4)
    for (std::size_t n = 0; n < rays.size(); ++n) {
      if (stop_requested()) continue;  // interrupted: the solve that follows says so
      const BeamRay& ray = rays[n];
      const CollimatedBeam& beam = beams_[ray.beam];
      for (std::size_t p = 0; p < paths; ++p) {
        const std::size_t first = paths == 1 ? 0 : p, last = paths == 1 ? nb : p + 1;
        for (std::size_t g = first; g < last; ++g) power[g] = beam.flux[g] * ray.area;
        const double floor = 1e-14 * *std::max_element(power.begin() + first, power.begin() + last);
        const RayEnd end = tracer[p]->trace(ray.start, beam.direction, [&](const RaySegment& s) {
          const glm::dvec3& w = s.direction;
          const double basis[kMoments] = {1.0,       w.x,       w.y,       w.z,       w.x * w.x,
                                          w.x * w.y, w.x * w.z, w.y * w.y, w.y * w.z, w.z * w.z};
          bool carries = false;
          for (std::size_t g = first; g < last; ++g) {
            const double sigma = sigma_t_[g * nc + s.cell], tau = sigma * s.length;
            const double left =
                tau > 1e-12 ? power[g] * -std::expm1(-tau) / sigma : power[g] * s.length;
            double* m = moments.data() + (g * nc + s.cell) * kMoments;
            for (int q = 0; q < kMoments; ++q) m[q] += left * basis[q] / volume;
            power[g] *= std::exp(-tau);
            carries = carries || power[g] > floor;
          }
          return carries;
        });
        if (end.kind == RayEnd::Kind::face)
          for (std::size_t g = first; g < last; ++g)
            outflow[static_cast<std::size_t>(end.face)][g] += power[g];
      }
    }
  }
  for (const Partial& p : partial) {
    if (p.moments.empty()) continue;  // a thread the runtime did not start
    for (std::size_t i = 0; i < p.moments.size(); ++i) out.moments[i] += p.moments[i];
    for (std::size_t f = 0; f < 6; ++f)
      for (std::size_t g = 0; g < nb; ++g) out.outflow[f][g] += p.outflow[f][g];
  }
  out.rays = rays.size() * paths;
  return out;
}

void BeamDeposition::compute(int threads) {
  const std::size_t nb = materials_.bins, nc = grid_.cell_count();
  // The largest change of a cell's G between two depositions, relative to the largest G.
  const auto change = [&](const Deposit& fine, const Deposit& coarse) {
    double top = 0.0, worst = 0.0;
    for (std::size_t gc = 0; gc < nb * nc; ++gc) {
      top = std::max(top, fine.moments[gc * kMoments]);
      worst =
          std::max(worst, std::abs(fine.moments[gc * kMoments] - coarse.moments[gc * kMoments]));
    }
    return top > 0.0 ? worst / top : 0.0;
  };
  int k = 2;
  Deposit coarse = deposit(k, threads);
  rays_ = coarse.rays;
  for (;;) {
    if (ray_count(2 * k) > kMaxRays || stop_requested()) {
      // No finer deposition affordable: the last one, with the last estimate (or none).
      moments_ = std::move(coarse.moments);
      outflow_ = coarse.outflow;
      samples_ = k;
      if (k == 2) error_ = std::nan("");  // not estimated
      return;
    }
    Deposit fine = deposit(2 * k, threads);
    rays_ += fine.rays;
    k *= 2;
    error_ = change(fine, coarse);
    if (error_ <= tolerance_) {
      moments_ = std::move(fine.moments);
      outflow_ = fine.outflow;
      samples_ = k;
      return;
    }
    coarse = std::move(fine);
  }
}

}  // namespace ordinate::rays
