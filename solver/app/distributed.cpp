#include "solver/app/distributed.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "solver/io/vtk_writer.hpp"
#include "solver/linear/decomposition.hpp"
#include "solver/linear/petsc_runtime.hpp"
#include "solver/linear/ranks.hpp"

namespace ordinate::app {
namespace {

/// The first and one-past-last cell of rank row `r` along an axis.
std::pair<std::size_t, std::size_t> span_of(const std::vector<std::size_t>& counts, int r) {
  std::size_t begin = 0;
  for (int q = 0; q < r; ++q) begin += counts[static_cast<std::size_t>(q)];
  return {begin, begin + counts[static_cast<std::size_t>(r)]};
}

/// Rank index -> its place in the process grid (PETSc's DMDA numbers x fastest).
std::array<int, 3> place_of(int rank, const std::array<int, 3>& ranks) {
  return {rank % ranks[0], (rank / ranks[0]) % ranks[1], rank / (ranks[0] * ranks[1])};
}

int rank_at(const std::array<int, 3>& place, const std::array<int, 3>& ranks) {
  return place[0] + ranks[0] * (place[1] + ranks[1] * place[2]);
}

}  // namespace

void check_distributable(const Simulation& sim, const linear::Decomposition& d) {
  const Scene& scene = sim.scene();
  const int dim = scene.dimension;
  const auto refuse = [](const std::string& what) {
    throw DistributedRefused(what + " is not yet distributed across ranks: run it as one process");
  };
  if (scene.error_estimate) refuse("the error estimate (solver.error_estimate)");
  if (scene.wall_maps) refuse("the wall maps (output.wall_maps)");
  // DSA's diffusion solve reads 2 cells beyond a block (diffusion_ranks.hpp).
  if (scene.acceleration != Acceleration::none && sim.materials().any_scattering())
    for (int a = 0; a < dim; ++a)
      if (d.ranks[static_cast<std::size_t>(a)] > 1 &&
          *std::min_element(d.cells[static_cast<std::size_t>(a)].begin(),
                            d.cells[static_cast<std::size_t>(a)].end()) < 2)
        throw DistributedRefused(
            "DSA on blocks narrower than 2 cells (" +
            std::string("xyz").substr(static_cast<std::size_t>(a), 1) +
            " has a rank row of 1 cell) is not yet distributed: use fewer ranks along that axis, "
            "or solver.acceleration = \"none\"");
}

double RanksRecord::load_imbalance() const {
  if (sweep_seconds.empty()) return 0.0;
  double mean = 0.0, most = 0.0;
  for (double t : sweep_seconds)
    mean += t / static_cast<double>(sweep_seconds.size()), most = std::max(most, t);
  return mean > 0.0 ? most / mean - 1.0 : 0.0;
}

/// A graded index: the face f a block shares with another carries the two cells' mean
/// eta^2 [bin][face cell], as the whole grid's interior faces do (a wall would take the
/// index at itself). The block's cells start at `first` and number `count` per axis.
static std::vector<double> shared_face_eta(const Simulation& sim, int f,
                                           const std::array<std::size_t, 3>& first,
                                           const std::array<std::size_t, 3>& count) {
  const mesh::StructuredGrid& whole = sim.grid();
  const std::vector<double>& eta = sim.materials().eta;
  const std::size_t bins = sim.bins().count(), cells = whole.cell_count();
  const int axis = f / 2;
  std::vector<std::array<std::size_t, 2>> pairs;  // (own cell, neighbour) in the face's order
  for (std::size_t k = 0; k < count[2]; ++k)
    for (std::size_t j = 0; j < count[1]; ++j)
      for (std::size_t i = 0; i < count[0]; ++i) {
        std::array<std::size_t, 3> at{i, j, k};
        if (at[static_cast<std::size_t>(axis)] !=
            (f % 2 ? count[static_cast<std::size_t>(axis)] - 1 : 0))
          continue;
        std::array<std::size_t, 3> own{first[0] + i, first[1] + j, first[2] + k}, other = own;
        other[static_cast<std::size_t>(axis)] = f % 2 ? own[static_cast<std::size_t>(axis)] + 1
                                                      : own[static_cast<std::size_t>(axis)] - 1;
        pairs.push_back(
            {whole.index(own[0], own[1], own[2]), whole.index(other[0], other[1], other[2])});
      }
  std::vector<double> shared;
  shared.resize(bins * pairs.size());
  for (std::size_t g = 0; g < bins; ++g)
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      const double a = eta[g * cells + pairs[p][0]], b = eta[g * cells + pairs[p][1]];
      shared[g * pairs.size() + p] = std::sqrt(0.5 * (a * a + b * b));
    }
  return shared;
}

RankBlock::RankBlock(const Simulation& sim, int threads)
    : whole_(sim),
      decomposition_(linear::decompose(sim.scene().dimension, sim.scene().cells,
                                       sim.scene().process_grid, sim.scene().process_grid_where)) {
  const Scene& scene = sim.scene();
  const int dim = scene.dimension;
  const linear::Decomposition& d = decomposition_;
  const int me = linear::rank();
  // This rank's block: its cells, its bounds, its faces across ranks.
  const auto [first, count] = extent(me);
  Scene block = scene;
  RankFaces faces;
  faces.ranks = d.ranks;
  faces.coordinate = place_of(me, d.ranks);
  faces.sweep_groups = sim.boundaries().sweep_groups();
  faces.sweep_stages = sim.boundaries().sweep_stages();
  faces.cells_per_rank = d.cells;
  faces.pipeline_items = scene.pipeline_items;
  faces.pipeline_slabs = scene.pipeline_slabs;
  for (int a = 0; a < dim; ++a)
    faces.domain_extent =
        std::max(faces.domain_extent, scene.upper[static_cast<std::size_t>(a)] -
                                          scene.lower[static_cast<std::size_t>(a)]);
  for (int a = 0; a < dim; ++a) {
    const auto i = static_cast<std::size_t>(a);
    faces.periodic[i] = scene.boundaries[2 * i].kind == FaceKind::periodic;
    const double h = (scene.upper[i] - scene.lower[i]) / static_cast<double>(scene.cells[i]);
    block.cells[i] = count[i];
    block.lower[i] = scene.lower[i] + h * static_cast<double>(first[i]);
    block.upper[i] = first[i] + count[i] == scene.cells[i]
                         ? scene.upper[i]
                         : scene.lower[i] + h * static_cast<double>(first[i] + count[i]);
    for (int side = 0; side < 2; ++side) {
      std::array<int, 3> next = faces.coordinate;
      next[i] += side ? 1 : -1;
      if (d.ranks[i] > 1 &&
          scene.boundaries[static_cast<std::size_t>(2 * a + side)].kind == FaceKind::periodic &&
          (next[i] < 0 || next[i] >= d.ranks[i])) {
        next[i] = side ? 0 : d.ranks[i] - 1;  // the rank at the axis's other end
        faces.wrap[static_cast<std::size_t>(2 * a + side)] = rank_at(next, d.ranks);
        continue;
      }
      if (next[i] < 0 || next[i] >= d.ranks[i]) continue;
      const int f = 2 * a + side;
      faces.neighbour[static_cast<std::size_t>(f)] = rank_at(next, d.ranks);
      block.boundaries[static_cast<std::size_t>(f)] =
          BoundarySpec{};  // its inflow comes from that rank
    }
  }
  for (int f = 0; f < 2 * dim; ++f)
    if (faces.interface(f))
      block.shared_face_eta[static_cast<std::size_t>(f)] = shared_face_eta(sim, f, first, count);
  // Sampling and estimates belong to the whole scene (rank 0's); the block only solves.
  block.probes.clear();
  block.probe_references.clear();
  block.averages.clear();
  block.lines.clear();
  block.targets.clear();
  block.first_collision = FirstCollisionMode::off;
  block.scattering_order_given = true;
  block.scattering_elsewhere = sim.materials().any_scattering();
  block.graded_elsewhere = sim.materials().graded_index();
  block.domain_faces = Scene::DomainFaces{sim.boundaries().lag_reason(), sim.boundaries().closed()};
  part_ = std::make_unique<Simulation>(block, threads);
  part_->set_rank_faces(faces);
  // Every rank must take the same path through the solve: whether it iterates, and by
  // which method, follows from scattering (built in every block where the scene scatters
  // anywhere) and refraction (the frequency shift, which would also decide it, is refused
  // above), so each has to be on in every block or none.
  for (const Effect& e : part_->effects()) {
    if (e.name != "scattering" && e.name != "refraction") continue;
    const bool somewhere = linear::any_over_ranks(e.on),
               everywhere = !linear::any_over_ranks(!e.on);
    if (somewhere != everywhere)
      throw DistributedRefused("the effect '" + e.name +
                               "' is on in some ranks' blocks and off in others': such "
                               "scenes are not yet distributed; run it as one process");
  }
}

std::pair<std::array<std::size_t, 3>, std::array<std::size_t, 3>> RankBlock::extent(int r) const {
  const linear::Decomposition& d = decomposition_;
  const std::array<int, 3> place = place_of(r, d.ranks);
  std::array<std::size_t, 3> first{0, 0, 0}, count{1, 1, 1};
  for (int a = 0; a < whole_.scene().dimension; ++a) {
    const auto i = static_cast<std::size_t>(a);
    const auto [b, e] = span_of(d.cells[i], place[i]);
    first[i] = b;
    count[i] = e - b;
  }
  return {first, count};
}

std::vector<double> RankBlock::gather(const std::vector<double>& block_field,
                                      std::size_t inner) const {
  const std::vector<double> all = linear::gather_on_root(block_field);
  if (linear::rank() != 0) return {};
  const mesh::StructuredGrid& grid = whole_.grid();
  const std::size_t outer = block_field.size() / (part_->grid().cell_count() * inner);
  std::vector<double> field(outer * grid.cell_count() * inner, 0.0);
  std::size_t at = 0;
  for (int r = 0; r < linear::rank_count(); ++r) {
    const auto [f0, n] = extent(r);
    for (std::size_t o = 0; o < outer; ++o)
      for (std::size_t k = 0; k < n[2]; ++k)
        for (std::size_t j = 0; j < n[1]; ++j)
          for (std::size_t i = 0; i < n[0]; ++i) {
            const std::size_t c = grid.index(f0[0] + i, f0[1] + j, f0[2] + k);
            std::copy_n(all.data() + at, inner, field.data() + (o * grid.cell_count() + c) * inner);
            at += inner;
          }
  }
  return field;
}

std::vector<double> RankBlock::block_of(const std::vector<double>& whole_field,
                                        std::size_t inner) const {
  const mesh::StructuredGrid& grid = whole_.grid();
  const std::size_t outer = whole_field.size() / (grid.cell_count() * inner);
  const auto [f0, n] = extent(linear::rank());
  std::vector<double> field;
  field.reserve(outer * n[0] * n[1] * n[2] * inner);
  for (std::size_t o = 0; o < outer; ++o)
    for (std::size_t k = 0; k < n[2]; ++k)
      for (std::size_t j = 0; j < n[1]; ++j)
        for (std::size_t i = 0; i < n[0]; ++i) {
          const double* v =
              whole_field.data() +
              (o * grid.cell_count() + grid.index(f0[0] + i, f0[1] + j, f0[2] + k)) * inner;
          field.insert(field.end(), v, v + inner);
        }
  return field;
}

void sum_faces_over_ranks(SolveResult& result) {
  for (auto& f : result.faces) {
    linear::sum_over_ranks(f.inflow);
    linear::sum_over_ranks(f.outflow);
  }
  result.negative_fixups =
      static_cast<std::size_t>(linear::sum_over_ranks(static_cast<double>(result.negative_fixups)));
}

Balance sum_over_ranks(const Balance& b) {
  std::vector<double> v{b.emission,       b.absorption,        b.storage,      b.frequency_gain,
                        b.frequency_loss, b.frequency_leakage, b.storage_scale};
  v.insert(v.end(), b.inflow.begin(), b.inflow.end());
  v.insert(v.end(), b.outflow.begin(), b.outflow.end());
  v.insert(v.end(), b.registered_loss.begin(), b.registered_loss.end());
  linear::sum_over_ranks(v);
  Balance s;
  s.emission = v[0], s.absorption = v[1], s.storage = v[2], s.frequency_gain = v[3],
  s.frequency_loss = v[4], s.frequency_leakage = v[5], s.storage_scale = v[6];
  std::copy_n(v.begin() + 7, 6, s.inflow.begin());
  std::copy_n(v.begin() + 13, 6, s.outflow.begin());
  std::copy_n(v.begin() + 19, kMaxRegisteredTerms, s.registered_loss.begin());
  return s;
}

bool writes_pieces(const Scene& scene) {
  if (linear::rank_count() < 2) return false;
  const std::size_t cells = scene.cells[0] * scene.cells[1] * scene.cells[2];
  return scene.pieces == OutputPieces::per_rank ||
         (scene.pieces == OutputPieces::automatic && cells > kGatheredCellsAtMost);
}

std::string RankBlock::write_pieces(const std::filesystem::path& dir, int step, double time,
                                    const std::vector<double>& block_moments) const {
  const Scene& scene = whole_.scene();
  const Simulation& part = *part_;
  const int me = linear::rank();
  const io::PieceFile mine = io::write_vti_piece(
      dir, scene.name, step, me, time, part.grid(), extent(me).first, part.moments(block_moments),
      part.materials(), io::binned_fields(whole_.materials(), whole_.bins()), whole_.bins(),
      scene.units);
  linear::any_over_ranks(false);  // every piece is on disk before the .pvti lists it
  if (me != 0) return io::level_file(scene.name, step, "pvti");
  std::vector<io::PieceExtent> pieces;
  for (int r = 0; r < linear::rank_count(); ++r) {
    const auto [first, count] = extent(r);
    pieces.push_back({first, count, io::piece_file(scene.name, step, r)});
  }
  return io::write_pvti(dir, scene.name, step, whole_.grid(), pieces, mine.arrays)
      .filename()
      .string();
}

SolveResult solve_distributed(const Simulation& sim, int threads, const IterationObserver& observer,
                              RanksRecord& record, const BlockMoments& with_block) {
  const int size = linear::rank_count();
  RankBlock block(sim, threads);
  Simulation& part = block.simulation();
  const linear::Decomposition& d = block.decomposition();
  const auto t0 = std::chrono::steady_clock::now();
  if (sim.first_collision()) {  // every rank traces the whole scene, each keeps its cells
    sim.trace_first_collision();
    part.take_uncollided(block.block_of(sim.first_collision()->cell_G(), 1),
                         sim.first_collision()->traces_beams(),
                         sim.first_collision()->traces_walls());
  }
  SolveResult result = part.solve(nullptr, observer);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  record.ranks = size;
  record.process_grid = d.ranks;
  record.cells = linear::gather_on_root({static_cast<double>(part.grid().cell_count())});
  record.sweep_seconds = linear::gather_on_root({result.sweep_seconds});
  record.solve_seconds = linear::gather_on_root({seconds});

  // The domain's faces: each rank's share of the currents across them; the moments,
  // block by block into the whole grid's layout [bin][cell][moment] on rank 0.
  sum_faces_over_ranks(result);
  if (with_block) {
    std::vector<double> total = result.moments;
    if (sim.first_collision()) {
      const std::vector<double> uncollided =
          block.block_of(sim.first_collision()->cell_moments(), kOutputMoments);
      for (std::size_t i = 0; i < total.size(); ++i) total[i] += uncollided[i];
    }
    with_block(block, total);
  }
  result.moments = block.gather(result.moments, static_cast<std::size_t>(kOutputMoments));
  result.scatter_moments.clear();
  if (sim.first_collision() && linear::rank() == 0) sim.add_first_collision(result);  // the totals
  return result;
}

}  // namespace ordinate::app
