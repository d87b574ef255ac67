#include "solver/terms/first_collision_source.hpp"

namespace ordinate {

FirstCollisionSource::FirstCollisionSource(const std::vector<double>& uncollided_G,
                                           const Scattering* scattering) {
  // Isotropic scattering only (one source term per cell): first_collision.hpp says where.
  if (!scattering) return;
  source_.assign(uncollided_G.size(), 0.0);
  scattering->in_scatter(uncollided_G.data(), source_);
}

std::string FirstCollisionSource::reason() const {
  return source_.empty()
             ? "volume emission traced as uncollided flux; no scattering, so no collided source"
             : "volume emission traced as uncollided flux; sigma_s G_u / 4 pi is the collided "
               "source";
}

void FirstCollisionSource::add_moment_source(const PhaseShape&, int, double,
                                             std::vector<double>& source) const {
  for (std::size_t i = 0; i < source_.size() && i < source.size(); ++i) source[i] += source_[i];
}

}  // namespace ordinate
