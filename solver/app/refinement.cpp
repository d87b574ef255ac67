#include "solver/app/refinement.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "solver/io/deck_reader.hpp"

namespace ordinate::app {
namespace {

std::string join(const std::vector<std::size_t>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s;
}

std::string shown(const char* format, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace

std::string exact_number(double v) { return shown("%.17g", v); }

std::string per_bin_emissivity(const Scene& s) {
  for (int f = 0; f < 2 * s.dimension; ++f)
    if (s.boundaries[static_cast<std::size_t>(f)].emissivity.size() > 1)
      return std::string("boundary.") + kFaceNames[static_cast<std::size_t>(f)] +
             ".emissivity is a list per bin of this deck's bins";
  return "";
}

Refinement refine(const Scene& base, const std::string& axis, int level) {
  return refine_by(base, axis, std::pow(2.0, level));
}

Refinement refine_by(const Scene& base, const std::string& axis, double factor) {
  auto scaled = [&](std::size_t n) {
    return std::max<std::size_t>(
        1, static_cast<std::size_t>(std::llround(static_cast<double>(n) * factor)));
  };
  Refinement r;
  if (axis == "space") {
    std::vector<std::size_t> cells;
    for (int a = 0; a < base.dimension; ++a) {
      cells.push_back(scaled(base.cells[static_cast<std::size_t>(a)]));
      r.spacing = std::max(r.spacing, (base.upper[static_cast<std::size_t>(a)] -
                                       base.lower[static_cast<std::size_t>(a)]) /
                                          static_cast<double>(cells.back()));
    }
    r.resolution = "cells " + join(cells);
    r.overrides = {"grid.cells=[" + join(cells) + "]"};
  } else if (axis == "angle") {
    auto even = [](std::size_t n) { return std::max<std::size_t>(2, n + (n % 2)); };
    const std::size_t n_mu = even(scaled(static_cast<std::size_t>(base.n_mu)));
    // A 1D slab with mu along its axis does not depend on phi: only mu moves.
    const bool slab = base.dimension == 1 && base.polar_axis == quadrature::PolarAxis::x;
    const std::size_t n_phi = slab ? static_cast<std::size_t>(base.n_phi)
                                   : even(scaled(static_cast<std::size_t>(base.n_phi)));
    r.resolution = "n_mu " + std::to_string(n_mu) + " n_phi " + std::to_string(n_phi);
    r.spacing = 1.0 / static_cast<double>(slab ? n_mu : n_mu * n_phi);
    r.overrides = {"angles.n_mu=" + std::to_string(n_mu), "angles.n_phi=" + std::to_string(n_phi)};
  } else if (axis ==
             "rays") {  // the first-collision quadrature: a quarter of the tolerance per level
    r.spacing = base.first_collision_tolerance / (factor * factor);
    r.resolution = "first-collision tolerance " + shown("%.3g", r.spacing);
    r.overrides = {"solver.first_collision_tolerance=" + exact_number(r.spacing)};
  } else if (axis == "time") {
    const bool by_cfl = base.time.step == 0.0;
    r.spacing = (by_cfl ? base.time.cfl : base.time.step) / factor;
    r.resolution = (by_cfl ? "cfl " : "dt ") + shown("%.6g", r.spacing);
    r.overrides = {(by_cfl ? "time.cfl=" : "time.step=") + exact_number(r.spacing)};
  } else if (axis == "frequency") {
    if (!base.redistribution.empty())
      throw io::DeckError(base.deck_path +
                          ": frequency.redistribution is a matrix per bin of this deck's bins: the "
                          "frequency axis cannot be refined or coarsened");
    if (const std::string why = per_bin_emissivity(base); !why.empty())
      throw io::DeckError(base.deck_path + ": " + why +
                          ": the frequency axis cannot be refined or coarsened");
    // Refining splits every bin into 2^level equal bins; coarsening merges runs of 2^-level
    // (the last run may be shorter), so the levels' edges nest.
    const auto& e = base.frequency_edges;
    std::vector<double> edges;
    if (factor >= 1.0) {
      const std::size_t split = scaled(1);
      for (std::size_t g = 0; g + 1 < e.size(); ++g)
        for (std::size_t k = 0; k < split; ++k)
          edges.push_back(e[g] +
                          (e[g + 1] - e[g]) * static_cast<double>(k) / static_cast<double>(split));
    } else {
      const std::size_t merge = static_cast<std::size_t>(std::llround(1.0 / factor));
      for (std::size_t g = 0; g + 1 < e.size(); g += merge) edges.push_back(e[g]);
    }
    edges.push_back(e.back());
    std::string list;
    for (double v : edges) list += (list.empty() ? "" : ", ") + exact_number(v);
    const std::size_t bins = edges.size() - 1;
    r.resolution = "bins " + std::to_string(bins);
    r.spacing = 1.0 / static_cast<double>(bins);
    // The whole table, so that a deck giving min/max/bins takes the edges instead.
    r.overrides = {"frequency={ edges = [" + list + "] }"};
  } else {
    throw io::DeckError("unknown resolution axis '" + axis +
                        "' (space, angle, frequency, time, rays)");
  }
  return r;
}

}  // namespace ordinate::app
