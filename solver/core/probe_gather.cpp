#include "solver/core/probe_gather.hpp"

#include <algorithm>

namespace ordinate {

ProbeGatherDecision decide_probe_gather(const Scene& scene, const MaterialFields& m,
                                        bool first_collision_on) {
  ProbeGatherDecision d;
  const std::string where =
      " [output.probe_method = \"" +
      std::string(scene.probe_method == ProbeMethod::final_gather  ? "final_gather"
                  : scene.probe_method == ProbeMethod::interpolate ? "interpolate"
                                                                   : "auto") +
      "\"]";
  if (scene.probes.empty()) {
    d.reason = "no probes";
    return d;
  }
  if (scene.probe_method == ProbeMethod::interpolate) {
    d.reason = "probes interpolated between cell centres" + where;
    return d;
  }
  if (scene.probe_method == ProbeMethod::final_gather) {
    d.on = true;
    d.reason = "asked for" + where;
  } else if (scene.time.transient || m.any_anisotropy() || !m.angular_source.empty() ||
             !m.sigma_a_angular.empty() || !m.sigma_s_angular.empty()) {
    d.reason = "a transient, anisotropic or directional scene: probes interpolated" + where;
    return d;
  } else if (!first_collision_on || !m.any_scattering()) {
    d.reason = std::string(!first_collision_on ? "no ray effects expected"
                                               : "no scattering: the traced part is the answer") +
               ", probes interpolated" + where;
    return d;
  } else {
    d.on = true;
    d.reason = "ray effects expected (first collision on) in a scattering medium" + where;
  }
  d.reason =
      "each probe gathered along curved rays over the sphere from the solved source" +
      std::string(first_collision_on ? " (collided part; the uncollided at the point)" : "") +
      ": " + d.reason;
  return d;
}

GatheredProbes::GatheredProbes(const Scene& scene, const mesh::StructuredGrid& grid,
                               const MaterialFields& m, const FrequencyBins& bins,
                               const BoundaryConditions& boundaries,
                               const std::vector<double>& bin_G,
                               std::shared_ptr<const FirstCollision> uncollided,
                               PhysicalConstants constants, bool per_bin, int threads,
                               std::shared_ptr<GatherCache> cache)
    : gather_(scene, grid, m, bins, boundaries, bin_G, uncollided != nullptr,
              uncollided && uncollided->traces_walls(), scene.first_collision_tolerance),
      uncollided_(std::move(uncollided)),
      materials_(m),
      bins_(bins),
      constants_(constants),
      per_bin_(per_bin),
      threads_(threads),
      cache_(std::move(cache)) {}

MomentFields GatheredProbes::at(const mesh::StructuredGrid& grid, const glm::dvec3& x) const {
  const std::array<double, 3> key{x.x, x.y, x.z};
  std::vector<double> raw;
  {
    const std::lock_guard<std::mutex> lock(cache_->mutex);
    if (const auto known = cache_->raw.find(key); known != cache_->raw.end()) raw = known->second;
  }
  if (raw.empty()) {
    raw = gather_.at(x, threads_).moments;
    if (uncollided_) {
      const std::vector<double> exact = uncollided_->moments_at(x);
      for (std::size_t i = 0; i < raw.size() && i < exact.size(); ++i) raw[i] += exact[i];
    }
    const std::lock_guard<std::mutex> lock(cache_->mutex);
    cache_->raw[key] = raw;
  }
  std::vector<double> index(bins_.count(), 1.0);
  if (const auto cell = grid.locate(x)) {
    const std::size_t c = grid.index((*cell)[0], (*cell)[1], (*cell)[2]), nc = grid.cell_count();
    for (std::size_t g = 0; g < bins_.count(); ++g) index[g] = materials_.group_index[g * nc + c];
  }
  return compute_moments(raw, index, bins_, constants_, per_bin_);
}

}  // namespace ordinate
