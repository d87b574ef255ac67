#include "solver/sweep/sweep_layout.hpp"

#include <algorithm>
#include <cmath>

namespace ordinate {

std::vector<double> SweepBatch::by_lane(const std::vector<double>& per_ordinate, int terms) const {
  const std::size_t L = static_cast<std::size_t>(padded_lanes), T = static_cast<std::size_t>(terms);
  std::vector<double> out(T * L, 0.0);
  for (std::size_t t = 0; t < T; ++t)
    for (std::size_t l = 0; l < ordinates.size(); ++l)
      out[t * L + l] = per_ordinate[ordinates[l] * T + t];
  return out;
}

std::vector<double> SweepBatch::by_term(const std::vector<double>& per_ordinate, int terms) const {
  const std::size_t L = static_cast<std::size_t>(padded_lanes), T = static_cast<std::size_t>(terms),
                    P = static_cast<std::size_t>(padded_terms(terms));
  std::vector<double> out(L * P, 0.0);
  for (std::size_t l = 0; l < ordinates.size(); ++l)
    for (std::size_t t = 0; t < T; ++t) out[l * P + t] = per_ordinate[ordinates[l] * T + t];
  return out;
}

SweepLayout::SweepLayout(const mesh::StructuredGrid& grid,
                         const quadrature::ProductQuadrature& quadrature,
                         const std::vector<std::vector<std::size_t>>& groups,
                         const std::vector<std::vector<std::size_t>>& stages, int chunks) {
  for (const auto& stage : stages) {
    stages_.emplace_back();
    for (std::size_t group : stage) {
      const auto& members = groups[group];
      if (members.empty()) continue;
      // Whole registers per batch: split the group's registers as evenly as possible.
      const std::size_t n = members.size(), W = static_cast<std::size_t>(sweep::kLaneWidth);
      const std::size_t registers = (n + W - 1) / W;
      const std::size_t parts =
          std::min<std::size_t>(registers, static_cast<std::size_t>(std::max(1, chunks)));
      for (std::size_t p = 0; p < parts; ++p) {
        SweepBatch batch;
        const std::size_t begin = std::min(n, p * registers / parts * W),
                          end = std::min(n, (p + 1) * registers / parts * W);
        batch.ordinates.assign(members.begin() + static_cast<std::ptrdiff_t>(begin),
                               members.begin() + static_cast<std::ptrdiff_t>(end));
        batch.padded_lanes = static_cast<int>((batch.ordinates.size() + W - 1) / W * W);
        const glm::dvec3& first = quadrature[batch.ordinates.front()].omega;
        for (int a = 0; a < 3; ++a) {
          batch.positive[a] = first[a] > 0.0;
          for (int l = 0; l < batch.padded_lanes; ++l) {
            const std::size_t d =
                batch.ordinates[l < batch.real_lanes() ? static_cast<std::size_t>(l) : 0];
            batch.coefficient[a].push_back(
                a < grid.dimension() ? std::abs(quadrature[d].omega[a]) / grid.spacing(a) : 0.0);
          }
        }
        max_lanes_ = std::max(max_lanes_, batch.lanes());
        stages_.back().push_back(batches_.size());
        batches_.push_back(std::move(batch));
      }
    }
  }
}

}  // namespace ordinate
