#include <fcntl.h>
#include <omp.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/app/commands.hpp"
#include "solver/app/companions.hpp"
#include "solver/app/cost_estimate.hpp"
#include "solver/app/distributed.hpp"
#include "solver/app/progress.hpp"
#include "solver/app/run_support.hpp"
#include "solver/core/balance.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/reference_check.hpp"
#include "solver/core/simulation.hpp"
#include "solver/core/time_stepper.hpp"
#include "solver/io/camera_writer.hpp"
#include "solver/io/checkpoint.hpp"
#include "solver/io/csv_writer.hpp"
#include "solver/io/deck_reader.hpp"
#include "solver/io/json_writer.hpp"
#include "solver/io/summary_writer.hpp"
#include "solver/io/vtk_writer.hpp"
#include "solver/linear/decomposition.hpp"
#include "solver/linear/petsc_runtime.hpp"
#include "solver/linear/ranks.hpp"
#include "solver/problem/interruption.hpp"
#include "solver/rays/camera.hpp"

// What a run leaves in its output directory and prints at its end: the directory made
// ready (never a file the program did not create overwritten), CSV files, error bars,
// the summary's records and the last line.

namespace ordinate::app {

/// NAME_NNNN.vti, NAME_NNNN.pvti and its pieces NAME_NNNN_pRRRR.vti: the only file names
/// a run writes for its time levels.
static bool is_time_level(const std::string& file, const std::string& name) {
  if (file.rfind(name + "_", 0) != 0) return false;
  const std::string rest = file.substr(name.size() + 1);
  const auto digits = [&](std::size_t at, std::size_t n) {
    return rest.size() >= at + n && std::all_of(rest.begin() + static_cast<std::ptrdiff_t>(at),
                                                rest.begin() + static_cast<std::ptrdiff_t>(at + n),
                                                [](char c) { return c >= '0' && c <= '9'; });
  };
  return digits(0, 4) && (rest.substr(4) == ".vti" || rest.substr(4) == ".pvti" ||
                          (rest.size() == 14 && rest.substr(4, 2) == "_p" && digits(6, 4) &&
                           rest.ends_with(".vti")));
}

/// The values of attribute `key` (file=", Source=") in an XML file this program wrote.
static std::vector<std::string> attribute_values(const std::filesystem::path& xml,
                                                 const std::string& key) {
  std::vector<std::string> values;
  std::ifstream in(xml);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string open = key + "=\"";
  for (std::size_t at = text.find(open); at != std::string::npos; at = text.find(open, at + 1)) {
    const std::size_t begin = at + open.size(), end = text.find('"', begin);
    if (end == std::string::npos) break;
    values.push_back(text.substr(begin, end - begin));
  }
  return values;
}

/// The time levels a .pvd lists, with the pieces of those that are .pvti files.
std::vector<std::string> levels_listed(const std::filesystem::path& dir, const std::string& name,
                                       const std::vector<std::string>& levels) {
  std::vector<std::string> files;
  for (const std::string& f : levels) {
    if (!is_time_level(f, name)) continue;
    files.push_back(f);
    if (f.ends_with(".pvti"))
      for (const std::string& piece : attribute_values(dir / f, "Source"))
        if (is_time_level(piece, name)) files.push_back(piece);
  }
  return files;
}

/// Where a run writes: --restart's directory, --out, or runs/NAME.
static std::filesystem::path run_directory(const RunArguments& args, const Scene& scene) {
  return !args.restart_dir.empty() ? std::filesystem::path(args.restart_dir)
         : args.out_dir.empty()    ? std::filesystem::path("runs") / scene.name
                                   : std::filesystem::path(args.out_dir);
}

/// The CSV files and camera images a run of this scene writes beside its .pvd.
static std::vector<std::string> beside_files(const Scene& scene) {
  std::vector<std::string> files;
  for (const LineSpec& line : scene.lines) files.push_back(io::line_file(scene.name, line));
  if (!scene.probes.empty()) files.push_back(io::probe_spectra_file(scene.name));
  if (!scene.probes.empty() && scene.time.transient)
    files.push_back(io::probe_series_file(scene.name));
  for (const CameraSpec& camera : scene.cameras)
    for (const char* extension : {"vti", "png"})
      files.push_back(rays::camera_file(scene.name, camera.name, extension));
  for (int f = 0; f < 2 * scene.dimension && scene.wall_maps; ++f)
    if (scene.boundaries[static_cast<std::size_t>(f)].kind != FaceKind::periodic)
      files.push_back(io::wall_map_file(scene.name, f));
  return files;
}

/// An Ordinate summary.json's document, or a discarded value where `summary` is not one.
static nlohmann::json ordinate_summary(const std::filesystem::path& summary) {
  std::ifstream in(summary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  nlohmann::json doc = io::parse_json(text);
  if (!doc.is_object() || !doc.contains("ordinate_version"))
    return nlohmann::json::value_t::discarded;
  return doc;
}

/// The "files" an Ordinate summary.json lists (empty when it is not one).
static std::vector<std::string> files_listed_in(const std::filesystem::path& summary) {
  const nlohmann::json doc = ordinate_summary(summary);
  std::vector<std::string> files;
  if (doc.is_discarded() || !doc.contains("files") || !doc["files"].is_array()) return files;
  for (const auto& f : doc["files"])
    if (f.is_string()) files.push_back(f.get<std::string>());
  return files;
}

namespace {
int held_lock = -1;  // the output directory's lock, while a run holds it
int open_runs = 0;   // OutputLockScope nesting
}  // namespace

OutputLockScope::OutputLockScope() { ++open_runs; }
OutputLockScope::~OutputLockScope() {
  if (--open_runs == 0 && held_lock >= 0) ::close(held_lock), held_lock = -1;
}

/// One run at a time per output directory: an advisory lock on the directory itself,
/// held until the outermost run ends (two runs into one --out would interleave their
/// files).
static void lock_directory(const std::filesystem::path& dir) {
  int& held = held_lock;
  if (held >= 0) return;  // this process holds it already (a restart, companion runs)
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;  // cannot be opened for the lock: the writes below will say why
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    throw OutputRefused("another Ordinate run is writing into " + dir.string() +
                        " (two runs into one directory would interleave their files): wait "
                        "for it to end or choose another --out");
  }
  held = fd;
}

/// Files that write_file_atomically left behind when a run was killed while writing one
/// of this deck's files: FILE.XXXXXX (mkstemp's six letters or digits) where FILE is a
/// name this deck writes. Removed before a run; nothing else is touched.
static void remove_stale_temporaries(const std::filesystem::path& dir, const Scene& scene,
                                     const std::vector<std::string>& ours) {
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string f = entry.path().filename().string();
    if (f.size() < 8 || f[f.size() - 7] != '.' || !entry.is_regular_file()) continue;
    const std::string base = f.substr(0, f.size() - 7), tail = f.substr(f.size() - 6);
    if (!std::all_of(tail.begin(), tail.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)); }))
      continue;
    const bool named = base == "summary.json" || base == scene.name + ".pvd" ||
                       base == scene.name + ".checkpoint" || is_time_level(base, scene.name) ||
                       std::find(ours.begin(), ours.end(), base) != ours.end();
    if (named) std::filesystem::remove(entry.path());
  }
}

/// The run's output directory, created and made ready. A run removes only what the
/// previous run of this deck wrote: the time levels its NAME.pvd lists (a shorter run
/// would otherwise leave stale ones), the CSV files its summary.json lists, and that
/// summary (so that a run that stops early never leaves the old summary beside new
/// files). It refuses to start where a NAME_NNNN.vti or one of its CSV files exists that
/// no run listed: that file may be the user's.
/// `kept`: time levels a restart continues from (the checkpoint's), left in place with
/// their pieces.
static std::filesystem::path output_dir(const RunArguments& args, const Scene& scene,
                                        const std::vector<std::string>& kept = {}) {
  namespace fs = std::filesystem;
  const fs::path dir = run_directory(args, scene);
  fs::create_directories(dir);
  lock_directory(dir);
  // summary.json and NAME.pvd are replaced only where this program wrote them for this
  // deck: a user's own, or another deck's summary, is refused.
  if (fs::exists(dir / "summary.json")) {
    const nlohmann::json doc = ordinate_summary(dir / "summary.json");
    if (doc.is_discarded())
      throw OutputRefused((dir / "summary.json").string() +
                          " exists and is not an Ordinate summary: a run would overwrite it; "
                          "move it or choose another --out");
    if (doc.contains("name") && doc["name"].is_string() && doc["name"] != scene.name)
      throw OutputRefused((dir / "summary.json").string() +
                          " belongs to a run of the deck named '" + doc["name"].get<std::string>() +
                          "': two decks' runs in one directory would remove each other's files; "
                          "choose another --out");
  }
  if (const fs::path pvd = dir / (scene.name + ".pvd"); fs::exists(pvd)) {
    std::ifstream in(pvd);
    std::string head(4096, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    if (head.find(io::kPvdMark) == std::string::npos)
      throw OutputRefused(pvd.string() +
                          " exists and this program did not write it: a run would overwrite it; "
                          "move it or choose another --out");
  }

  const std::vector<std::string> keep = levels_listed(dir, scene.name, kept);
  const std::vector<std::string> listed =
      levels_listed(dir, scene.name, attribute_values(dir / (scene.name + ".pvd"), "file"));
  for (const auto& f : listed)
    if (std::find(keep.begin(), keep.end(), f) == keep.end()) fs::remove(dir / f);
  const std::vector<std::string> ours = beside_files(scene);
  remove_stale_temporaries(dir, scene, ours);
  for (const std::string& f : files_listed_in(dir / "summary.json"))
    if (f.find('/') == std::string::npos && f.rfind(scene.name + "_", 0) == 0 &&
        (f.ends_with(".csv") || (f.rfind(scene.name + "_camera_", 0) == 0 &&
                                 (f.ends_with(".vti") || f.ends_with(".png")))))
      fs::remove(dir / f);
  // A checkpoint this program wrote (its magic says so) belongs to the run it continues:
  // a fresh run removes it, so that it can never be mixed with new output; a restart
  // replaces it as it goes. Any other file under that name is refused below.
  const fs::path checkpoint = dir / (scene.name + ".checkpoint");
  bool foreign_checkpoint = false;
  if (fs::exists(fs::symlink_status(checkpoint))) {
    foreign_checkpoint = !fs::is_regular_file(fs::symlink_status(checkpoint)) ||
                         !io::written_by_ordinate(checkpoint);
    if (!foreign_checkpoint && args.restart_dir.empty()) fs::remove(checkpoint);
  }
  if (foreign_checkpoint)
    throw OutputRefused(checkpoint.string() +
                        " exists and is not an Ordinate checkpoint: a run would overwrite it; "
                        "move it or choose another --out");
  fs::remove(dir / "summary.json");  // checked above: this deck's
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string f = entry.path().filename().string();
    if (is_time_level(f, scene.name) && std::find(keep.begin(), keep.end(), f) == keep.end())
      throw OutputRefused((dir / f).string() +
                          " exists and no earlier run of this deck listed it in " + scene.name +
                          ".pvd: a run would overwrite it; move it or choose another --out");
    if (std::find(ours.begin(), ours.end(), f) != ours.end())
      throw OutputRefused(
          (dir / f).string() + " exists and no earlier run of this deck listed it in its " +
          "summary.json: a run would overwrite it; move it or choose another --out");
  }
  return dir;
}

/// Line-outs and probe spectra of the final state, and in transients the probe series;
/// each file's name is appended to `files`.
void write_csv_files(const std::filesystem::path& dir, const Simulation& sim,
                     const std::vector<double>& raw, const std::vector<io::ProbeSample>* series,
                     std::vector<std::string>& files) {
  const Scene& scene = sim.scene();
  if (scene.lines.empty() && scene.probes.empty()) return;
  const MomentFields binned = sim.moments(raw, true);
  for (const LineSpec& line : scene.lines) {
    files.push_back(io::line_file(scene.name, line));
    io::write_line(dir / files.back(), line, sim.grid(), binned, sim.bins());
  }
  if (scene.probes.empty()) return;
  files.push_back(io::probe_spectra_file(scene.name));
  io::write_probe_spectra(dir / files.back(), scene.probes, sim.grid(), binned, sim.bins());
  if (!series) return;
  files.push_back(io::probe_series_file(scene.name));
  io::write_probe_series(dir / files.back(), scene.probes.size(), *series);
}

void write_cameras(const std::filesystem::path& dir, const Simulation& sim,
                   const std::vector<double>& raw, bool quiet, std::vector<std::string>& files) {
  const Scene& scene = sim.scene();
  if (scene.cameras.empty()) return;
  const MomentFields binned = sim.moments(raw, true);
  const rays::CameraScene view{scene,      sim.grid(),       sim.materials(),
                               sim.bins(), sim.boundaries(), binned.bin_incident_radiation};
  for (const CameraSpec& camera : scene.cameras) {
    if (stop_requested()) return;  // interrupted: no half-traced image is written
    const rays::CameraImage image = rays::render(camera, view, sim.threads());
    if (stop_requested()) return;
    for (const std::string& f :
         io::write_camera(dir, scene.name, camera, image, sim.bins(), scene.units))
      files.push_back(f);
    if (!quiet)
      std::printf("camera %s: %d x %d pixels, %zu of them off the domain, %zu ray steps, %.2f s\n",
                  camera.name.c_str(), image.nx, image.ny, image.missed, image.steps,
                  image.seconds);
    if (image.too_long > 0)
      std::printf(
          "warning: camera %s: %zu rays travelled 1000 domain sizes without leaving "
          "(a grazing ray in a 1D or 2D scene's unbounded axes): cut there\n",
          camera.name.c_str(), image.too_long);
  }
}

MomentFields moments_of(const Simulation& sim, const std::vector<double>& raw) {
  return sim.moments(raw);
}

/// Error bars when the deck or --estimate-error asks for them and the run converged
/// (an unconverged run's differences would measure the iteration, not the resolution).
std::optional<ErrorEstimate> error_estimate(const RunArguments& args, const Simulation& sim,
                                            const SolveResult& result, const MomentFields& moments,
                                            const Balance& balance, double solve_seconds) {
  if (!result.converged) return std::nullopt;
  if (args.estimate) {
    std::optional<ErrorEstimate> e = args.estimate(sim, moments, balance, solve_seconds);
    if (e && !args.quiet) print_error_estimate(*e);
    return e;
  }
  if (!(args.estimate_error || sim.scene().error_estimate)) return std::nullopt;
  ErrorEstimate e = estimate_errors(args.deck, args.overrides, sim, moments, balance, solve_seconds,
                                    sim.options().threads, !args.quiet, &result.scatter_moments);
  if (!args.quiet) print_error_estimate(e);
  return e;
}

/// The estimated error of G per cell, as the .vti carries it.
std::vector<io::ExtraArray> error_arrays(const std::optional<ErrorEstimate>& e, const Units units) {
  if (!e || e->cell_error.empty()) return {};
  return {{"incident_radiation_error", &e->cell_error,
           io::unit_names(units).radiance_integrated +
               " (estimated |error| of incident_radiation from the companion runs: summary.json "
               "error_estimate)"}};
}

/// What a run ends with: where the output went, then one line saying whether it
/// converged, the method that actually ran, its cost and, where the deck has reference
/// values, the worst error against them.
int finish(const RunArguments& args, const Simulation& sim, const SolveResult& result,
           const Balance& balance, const std::filesystem::path& dir, const MomentFields& moments,
           const io::RunTimings& timings, const io::TransientRecord* transient) {
  const int sweeps = transient ? transient->sweeps : result.sweeps;
  if (!args.quiet) {
    const io::TimeSplit split = io::time_split(result, timings, transient);
    SolveResult all;
    all.sweeps = split.sweep_count;
    all.sweep_seconds = split.sweeps;
    std::printf("output: %s (grind time %.2f ns/unknown/sweep, imbalance %.2e)\n",
                std::filesystem::absolute(dir).string().c_str(), io::grind_time_ns(all, sim.size()),
                balance.relative_imbalance());
    std::string line = result.converged     ? "converged"
                       : result.interrupted ? "interrupted"
                                            : "NOT converged";
    line += ": " + (result.method.empty() ? std::string("none") : result.method);
    char buf[256];
    if (transient) {
      const int done = static_cast<int>(transient->history.size());
      std::snprintf(buf, sizeof buf, "; %d of %d steps to t = %.6g, %d sweeps", done,
                    transient->steps, done ? transient->history.back().time : transient->start,
                    sweeps);
    } else {
      std::snprintf(buf, sizeof buf, "; %d iterations, %d sweeps", result.iterations, sweeps);
    }
    line += buf;
    // Where the time went: the run's whole set-up, solve (its sweeps, DSA and the rest)
    // and output.
    std::snprintf(
        buf, sizeof buf, ", %.3g s (set-up %.3g, sweeps %.3g, DSA %.3g, other %.3g, output %.3g)",
        timings.setup_seconds + timings.solve_seconds + timings.output_seconds,
        timings.setup_seconds, split.sweeps, split.dsa, split.other, timings.output_seconds);
    line += buf;
    const ReferenceComparison ref = compare_with_references(sim.scene(), sim.grid(), moments);
    if (ref.compared) {
      std::snprintf(buf, sizeof buf, "; references: worst %.2e at %s, %zu of %zu within %.0e",
                    ref.worst, ref.worst_at.c_str(), ref.within, ref.compared,
                    sim.scene().reference_tolerance);
      line += buf;
    }
    std::printf("%s\n", line.c_str());
  }
  if (result.input_invalid) {  // the deck's fault, found mid-run: a deck error with partial output
    report_failure(args, result.diagnosis +
                             " (output up to the last completed step written, summary labelled "
                             "input_invalid)");
    return 1;
  }
  if (!result.converged) {
    report_failure(args,
                   args.deck + ": " + result.diagnosis + " (output written, labelled unconverged)");
    return 2;
  }
  return 0;
}

/// output_dir, checked by rank 0 alone (it alone writes); every rank of a distributed
/// run learns whether to go on. Rank 0 rethrows a refusal; the others return nullopt.
std::optional<std::filesystem::path> output_dir_on_root(const RunArguments& args,
                                                        const Scene& scene,
                                                        const std::vector<std::string>& keep) {
  const bool distributed = linear::rank_count() > 1;
  if (linear::rank() != 0)
    return linear::broadcast_from_root(true) ? std::optional(run_directory(args, scene))
                                             : std::nullopt;
  try {
    std::filesystem::path dir = output_dir(args, scene, keep);
    if (distributed) linear::broadcast_from_root(true);
    return dir;
  } catch (const OutputRefused&) {
    if (distributed) linear::broadcast_from_root(false);
    throw;
  }
}

/// The summary's extra records: the caller's, and for a distributed run how the ranks
/// shared the work.
std::function<void(io::JsonWriter&)> summary_records(const RunArguments& args,
                                                     const RanksRecord* ranks, int dimension) {
  return [&args, ranks, dimension](io::JsonWriter& j) {
    if (args.summary_record) args.summary_record(j);
    if (!ranks) return;
    j.key("parallel").begin_object().field("ranks", ranks->ranks).key("process_grid").begin_array();
    for (int a = 0; a < dimension; ++a) j.value(ranks->process_grid[static_cast<std::size_t>(a)]);
    j.end_array()
        .field("cells_per_rank", ranks->cells)
        .field("sweep_seconds_per_rank", ranks->sweep_seconds)
        .field("solve_seconds_per_rank", ranks->solve_seconds)
        .field("load_imbalance", ranks->load_imbalance())
        .end_object();
  };
}

}  // namespace ordinate::app
