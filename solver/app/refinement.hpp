#pragma once
// One resolution axis of a deck (space, angle, frequency, time, rays) moved by a power
// of two, as --set overrides: what `ordinate study` refines and what the error
// estimate's companions coarsen.

#include <string>
#include <vector>

#include "solver/problem/scene.hpp"

namespace ordinate::app {

struct Refinement {
  std::vector<std::string> overrides;  // --set key=value pairs that put the deck at this level
  std::string resolution;              // what the level is, for tables: "cells 40, 40"
  /// The axis's resolution as one number, smaller is finer: the largest cell width;
  /// 1/ordinates (1/n_mu for a slab whose quadrature has phi along its axis); 1/bins;
  /// the time step (or cfl); the first-collision tolerance.
  double spacing = 0.0;
};

/// `axis` at 2^level times the deck's resolution (level < 0 coarsens: cells, n_mu and
/// n_phi rounded, kept even and >= 2; bins merged in runs of 2^-level; the time step
/// multiplied). Frequency refinement writes the bins as edges, which replace the
/// deck's [frequency] table: a deck with frequency.redistribution (a matrix per bin)
/// cannot be refined in frequency, and `refine` throws io::DeckError saying so.
Refinement refine(const Scene& base, const std::string& axis, int level);

/// The same for any factor (> 1 refines): cells and ordinates rounded (ordinates even,
/// at least 2), bins split into round(factor) or merged in runs of round(1 / factor).
Refinement refine_by(const Scene& base, const std::string& axis, double factor);

/// "%.17g": a number as an override writes it, exactly.
std::string exact_number(double v);
/// Non-empty (naming the face) where a wall's emissivity is a list per bin of this deck's
/// bins, which another bin count cannot take.
std::string per_bin_emissivity(const Scene& s);

}  // namespace ordinate::app
