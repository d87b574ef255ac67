#pragma once
// Probes by final gather (solver/rays/final_gather.hpp): each probe's moments from curved
// rays cast from the point over the sphere, integrating the solved source along them, plus
// the uncollided part at the point itself where the first-collision method traced it.
// Each probe is gathered once per set of fields (the summary, the spectra and the
// reference check ask for the same points).

#include <array>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "solver/core/first_collision.hpp"
#include "solver/core/moments.hpp"
#include "solver/rays/final_gather.hpp"

namespace ordinate {

/// Whether probes are gathered, and why (the effects report's line).
struct ProbeGatherDecision {
  bool on = false;
  std::string reason;
};
ProbeGatherDecision decide_probe_gather(const Scene& scene, const MaterialFields& m,
                                        bool first_collision_on);

/// The gathered raw moments ([bin][10]) of the points already gathered for one solution:
/// shared by every MomentFields made from it (the summary's and the spectra's ask alike).
struct GatherCache {
  std::mutex mutex;
  std::map<std::array<double, 3>, std::vector<double>> raw;
  std::size_t fingerprint = 0;  // of the solution's raw moments
};

class GatheredProbes : public ProbeGather {
 public:
  GatheredProbes(const Scene& scene, const mesh::StructuredGrid& grid, const MaterialFields& m,
                 const FrequencyBins& bins, const BoundaryConditions& boundaries,
                 const std::vector<double>& bin_G, std::shared_ptr<const FirstCollision> uncollided,
                 PhysicalConstants constants, bool per_bin, int threads,
                 std::shared_ptr<GatherCache> cache);
  MomentFields at(const mesh::StructuredGrid& grid, const glm::dvec3& x) const override;

 private:
  rays::FinalGather gather_;
  std::shared_ptr<const FirstCollision> uncollided_;
  const MaterialFields& materials_;
  const FrequencyBins& bins_;
  PhysicalConstants constants_;
  bool per_bin_;
  int threads_;
  std::shared_ptr<GatherCache> cache_;
};

}  // namespace ordinate
