// file_fuzz: a seeded mutation fuzzer for the two binary inputs a run reads besides its
// deck: checkpoints (`--restart`) and field images (`{ vti = ..., array = ... }`).
//
//   file_fuzz checkpoint|image [--inputs N] [--seed S] [--timeout SECONDS] [--only K]
//             [--dump DIR] WORK_DIR
//
// Seeds are written here, by the program's own writers: checkpoints of a few shapes
// (io::write_checkpoint), and .vti images in every encoding VTK writes (ASCII, base64
// inline, raw and base64 appended, zlib-compressed or not; cell and point data). Each
// input stacks one to four byte mutations on a seed: bits flipped, bytes and 8-byte
// words overwritten with extreme values (lengths of 2^63, NaN and infinity bit patterns),
// runs deleted, duplicated or inserted, the file truncated. Three checkpoints in four are
// then given a correct checksum again, so that the parser and validate_checkpoint behind
// the checksum are reached, not only the checksum test.
//
// An input passes when it is accepted, or refused the way a user sees it: a checkpoint by
// read_checkpoint or validate_checkpoint with std::runtime_error, an image by the deck
// reader with a DeckError (or the scene built on it with a MaterialError). Anything else
// fails: another exception, a crash, leak or undefined behaviour (the sanitizers in the
// build of scripts/sanitize), or one input past --timeout seconds.
//
// Input K of seed S is the same on every machine (std::mt19937_64); `--only K --dump DIR`
// writes it to DIR to reproduce a failure. Only files this program created in
// WORK_DIR/file_fuzz_<kind>/ are written or removed.
#include <unistd.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkLogger.h>
#include <vtkNew.h>
#include <vtkOutputWindow.h>
#include <vtkPointData.h>
#include <vtkXMLImageDataWriter.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/core/simulation.hpp"
#include "solver/io/checkpoint.hpp"
#include "solver/io/deck_reader.hpp"
#include "tests/fuzz/fuzz_options.hpp"

namespace {

namespace fs = std::filesystem;
namespace fuzz = ordinate::fuzz;
using fuzz::below;
using fuzz::Rng;

enum class Outcome { accepted, refused, failed };

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
}

// ---------------------------------------------------------------- mutations

const std::uint64_t kWords[] = {0,
                                1,
                                0xffffffffffffffffull,
                                0x8000000000000000ull,
                                0x7fffffffffffffffull,
                                0x7ff8000000000000ull,  // NaN
                                0x7ff0000000000000ull,  // +inf
                                0xfff0000000000000ull,  // -inf
                                0x0000000100000000ull,
                                0x00000000ffffffffull,
                                1u << 20,
                                3};

void mutate(std::string& b, Rng& rng) {
  if (b.empty()) {
    b.push_back(static_cast<char>(below(rng, 256)));
    return;
  }
  const std::size_t at = below(rng, b.size());
  switch (below(rng, 8)) {
    case 0:  // a flipped bit
      b[at] = static_cast<char>(b[at] ^ (1 << below(rng, 8)));
      break;
    case 1:  // a random byte
      b[at] = static_cast<char>(below(rng, 256));
      break;
    case 2:
    case 3: {  // an extreme 8-byte word (lengths, counts, doubles), aligned or not
      const std::uint64_t w = kWords[below(rng, std::size(kWords))];
      const std::size_t n = std::min<std::size_t>(8, b.size() - at);
      std::memcpy(b.data() + at, &w, n);
      break;
    }
    case 4:  // truncated
      b.resize(at);
      break;
    case 5: {  // a run deleted
      b.erase(at, 1 + below(rng, std::min<std::size_t>(256, b.size() - at)));
      break;
    }
    case 6: {  // a run duplicated
      const std::size_t n = 1 + below(rng, std::min<std::size_t>(256, b.size() - at));
      b.insert(at, b.substr(at, n));
      break;
    }
    default: {  // random bytes inserted
      std::string run(1 + below(rng, 32), '\0');
      for (char& c : run) c = static_cast<char>(below(rng, 256));
      b.insert(at, run);
      break;
    }
  }
}

// ---------------------------------------------------------------- checkpoints

/// A seed and what validate_checkpoint is asked to fit it to.
struct CheckpointSeed {
  std::string bytes;
  std::string name;
  int steps;
  std::size_t unknowns, moments, probes;
  double start, end;
};

CheckpointSeed checkpoint_seed(const fs::path& dir, int seed_number, std::size_t unknowns, int step,
                               std::size_t probes) {
  ordinate::io::Checkpoint c;
  c.fingerprint = "fingerprint of seed " + std::to_string(seed_number);
  c.state.step = step;
  for (std::size_t i = 0; i < unknowns; ++i) {
    c.state.psi.push_back(1.0 + 0.01 * static_cast<double>(i));
    c.state.psi_previous.push_back(0.5 + 0.01 * static_cast<double>(i));
  }
  const std::size_t moments = unknowns / 2;
  c.last_moments.assign(moments, 0.25);
  for (int s = 1; s <= step; ++s) {
    c.record.history.push_back({0.1 * s, 3, true, 1e-12, 0.0});
    c.record.output_times.push_back(0.1 * s);
  }
  c.record.sweeps = 7 * step;
  c.pvd = {{0.0, "seed_0000.vti"}, {0.1, "seed_0001.vti"}};
  for (int s = 0; s <= step; ++s)
    c.series.push_back({0.1 * s - 0.05, std::vector<double>(5 * probes, 1.0)});
  c.series.front().time = 0.0;
  const fs::path file = dir / ("seed_" + std::to_string(seed_number) + ".checkpoint");
  ordinate::io::write_checkpoint(file, c);
  return {read_bytes(file), "seed", 10, unknowns, moments, probes, 0.0, 1.0};
}

/// The checkpoint's own checksum (64-bit FNV-1a of everything before its last 8 bytes),
/// set again after a mutation so that what lies behind it is fuzzed too.
void resign(std::string& b) {
  if (b.size() < 16) return;
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t i = 0; i + 8 < b.size(); ++i)
    h = (h ^ static_cast<unsigned char>(b[i])) * 1099511628211ull;
  std::memcpy(b.data() + b.size() - 8, &h, 8);
}

Outcome fuzz_checkpoint(const CheckpointSeed& seed, const fs::path& file, std::string& failure) {
  try {
    const ordinate::io::Checkpoint c = ordinate::io::read_checkpoint(file);
    ordinate::io::validate_checkpoint(c, seed.name, seed.steps, seed.unknowns, seed.moments,
                                      seed.probes, seed.start, seed.end);
    return Outcome::accepted;
  } catch (const std::runtime_error&) {
    return Outcome::refused;
  } catch (const std::exception& e) {
    failure = std::string("unexpected exception: ") + e.what();
  } catch (...) {
    failure = "unexpected non-standard exception";
  }
  return Outcome::failed;
}

// ---------------------------------------------------------------- images

/// A 6 x 5 x 4-cell image (7 x 6 x 5 points) holding sigma_a and a second array, in one
/// of VTK's encodings; `points`: the arrays as point data.
std::string image_seed(const fs::path& dir, int encoding, bool compressed, bool points) {
  vtkNew<vtkImageData> image;
  image->SetDimensions(7, 6, 5);
  image->SetOrigin(0.0, 0.0, 0.0);
  image->SetSpacing(1.0 / 6, 1.0 / 5, 1.0 / 4);
  const vtkIdType n = points ? image->GetNumberOfPoints() : image->GetNumberOfCells();
  for (const char* name : {"sigma_a", "other"}) {
    vtkNew<vtkDoubleArray> a;
    a->SetName(name);
    a->SetNumberOfTuples(n);
    for (vtkIdType i = 0; i < n; ++i)
      a->SetValue(i, 0.5 + 1.2 * static_cast<double>(i) / static_cast<double>(n));
    if (points)
      image->GetPointData()->AddArray(a);
    else
      image->GetCellData()->AddArray(a);
  }
  vtkNew<vtkXMLImageDataWriter> writer;
  const fs::path file = dir / "seed.vti";
  writer->SetFileName(file.string().c_str());
  writer->SetInputData(image);
  writer->SetDataMode(encoding);  // vtkXMLWriter::Ascii (0), Binary (1), Appended (2)
  if (encoding == 2) writer->SetEncodeAppendedData(compressed ? 1 : 0);
  if (compressed)
    writer->SetCompressorTypeToZLib();
  else
    writer->SetCompressorTypeToNone();
  writer->Write();
  return read_bytes(file);
}

Outcome fuzz_image(const std::string& deck, const fs::path& deck_path, std::string& failure) {
  try {
    const ordinate::Scene scene = ordinate::io::read_deck_text(deck, deck_path.string());
    const ordinate::Simulation sim(scene, 1);
    (void)sim.size();
    return Outcome::accepted;
  } catch (const ordinate::io::DeckError&) {
    return Outcome::refused;
  } catch (const ordinate::MaterialError&) {
    return Outcome::refused;
  } catch (const std::exception& e) {
    failure = std::string("unexpected exception: ") + e.what();
  } catch (...) {
    failure = "unexpected non-standard exception";
  }
  return Outcome::failed;
}

const char* const kImageDeck = R"([problem]
name = "image_fuzz"
[grid]
cells = [6, 5, 4]
lower = [0.0, 0.0, 0.0]
upper = [1.0, 1.0, 1.0]
[angles]
n_mu = 2
n_phi = 4
[[region]]
sigma_a = { vti = "input.vti", array = "sigma_a" }
sigma_s = 0.5
source = 1.0
)";

// ---------------------------------------------------------------- driver

int usage() {
  std::fprintf(stderr,
               "usage: file_fuzz checkpoint|image [--inputs N] [--seed S] [--timeout SECONDS] "
               "[--only K] [--dump DIR] WORK_DIR\n");
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string kind = argv[1];
  if (kind != "checkpoint" && kind != "image") return usage();
  const fuzz::Options options = fuzz::parse_options(argc, argv, 2);
  if (!options.valid || options.operands.size() != 1) return usage();
  const std::uint64_t seed = options.seed;
  const fs::path work = options.operands.front();
  if (work.empty()) return usage();
  const fs::path dir = work / ("file_fuzz_" + kind);
  fs::create_directories(dir);
  // VTK reports each bad file on stderr; its error events, which the reader turns into
  // refusals, still fire.
  vtkOutputWindow::GetInstance()->SetDisplayModeToNever();
  vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);

  std::vector<CheckpointSeed> checkpoints;
  std::vector<std::string> images;
  if (kind == "checkpoint") {
    checkpoints.push_back(checkpoint_seed(dir, 0, 16, 1, 1));
    checkpoints.push_back(checkpoint_seed(dir, 1, 64, 3, 2));
    checkpoints.push_back(checkpoint_seed(dir, 2, 8, 2, 0));
  } else {
    for (int encoding = 0; encoding < 3; ++encoding)
      for (bool compressed : {false, true})
        for (bool points : {false, true})
          if (encoding > 0 || !compressed)
            images.push_back(image_seed(dir, encoding, compressed, points));
    std::ofstream(dir / "deck.toml") << kImageDeck;
  }
  const fs::path input_file = dir / (kind == "checkpoint" ? "input.checkpoint" : "input.vti");
  const std::size_t seeds = kind == "checkpoint" ? checkpoints.size() : images.size();

  std::size_t refused = 0, failed = 0;
  double slowest = 0.0;
  std::size_t slowest_input = 0;
  const auto start = std::chrono::steady_clock::now();
  const std::size_t first = options.first(), last = options.last();
  for (std::size_t k = first; k < last; ++k) {
    Rng rng = fuzz::stream_of(seed, k);
    const std::size_t s = below(rng, seeds);
    std::string bytes = kind == "checkpoint" ? checkpoints[s].bytes : images[s];
    const std::size_t n = 1 + below(rng, 4);
    for (std::size_t m = 0; m < n; ++m) mutate(bytes, rng);
    if (kind == "checkpoint" && below(rng, 4) != 0) resign(bytes);
    write_bytes(input_file, bytes);
    if (!options.dump.empty())
      write_bytes(fs::path(options.dump) / ("input_" + std::to_string(k)), bytes);
    const auto t0 = std::chrono::steady_clock::now();
    std::string failure;
    const Outcome outcome = fuzz::with_hang_alarm(k, options.timeout, [&] {
      return kind == "checkpoint" ? fuzz_checkpoint(checkpoints[s], input_file, failure)
                                  : fuzz_image(kImageDeck, dir / "deck.toml", failure);
    });
    if (outcome == Outcome::failed) {
      std::fprintf(stderr, "FAIL input %zu (seed %llu): %s\n", k,
                   static_cast<unsigned long long>(seed), failure.c_str());
      ++failed;
    }
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (t > slowest) slowest = t, slowest_input = k;
    refused += outcome == Outcome::refused;
  }
  // The seeds must be accepted unmutated, or the fuzzing would test nothing but refusals.
  std::size_t seeds_refused = 0;
  for (std::size_t s = 0; s < seeds; ++s) {
    write_bytes(input_file, kind == "checkpoint" ? checkpoints[s].bytes : images[s]);
    std::string failure;
    const Outcome outcome = kind == "checkpoint"
                                ? fuzz_checkpoint(checkpoints[s], input_file, failure)
                                : fuzz_image(kImageDeck, dir / "deck.toml", failure);
    if (outcome != Outcome::accepted) {
      std::fprintf(stderr, "FAIL seed %zu is not accepted unmutated %s\n", s, failure.c_str());
      ++seeds_refused;
    }
  }
  std::error_code ec;
  for (const char* f : {"input.checkpoint", "input.vti", "seed.vti", "deck.toml",
                        "seed_0.checkpoint", "seed_1.checkpoint", "seed_2.checkpoint"})
    fs::remove(dir / f, ec);
  fs::remove(dir, ec);  // only if empty: nothing of anyone else's
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::size_t count = last - first;
  std::printf(
      "file_fuzz %s: %zu inputs from %zu seeds (seed %llu): %zu accepted, %zu refused, %zu "
      "failed; %.1f s, %.0f inputs/s, slowest input %zu at %.3f s\n",
      kind.c_str(), count, seeds, static_cast<unsigned long long>(seed), count - refused - failed,
      refused, failed, total, static_cast<double>(count) / total, slowest_input, slowest);
  return failed == 0 && seeds_refused == 0 ? 0 : 1;
}
