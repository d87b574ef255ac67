// deck_fuzz: a seeded mutation fuzzer for the deck reader and the field evaluation that
// follows it. Each input is a seed deck (every .toml under the directories given) with
// one to four mutations stacked: byte edits, numbers swapped for extreme values (inf,
// nan, 1e308, 1e-320, 2^31, -0), strings for hostile ones (paths, XML, control bytes),
// lines deleted, duplicated or spliced from another seed, table headers inserted. An
// input passes when it is read, or refused with a DeckError (a bad deck), or when the
// scene it gives, small enough to build, is refused with a MaterialError. Anything else
// fails: another exception (here), a crash, leak or undefined behaviour (the sanitizers
// in the build of scripts/sanitize), or one input running past --timeout seconds.
//
//   deck_fuzz [--inputs N] [--seed S] [--timeout SECONDS] [--only K] [--dump DIR] SEED_DIR...
//
// Input K of seed S is the same on every machine (std::mt19937_64, no other randomness):
// `--only K --dump DIR` writes it to DIR/input_K.toml to reproduce a failure.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "solver/core/simulation.hpp"
#include "solver/io/deck_reader.hpp"
#include "tests/fuzz/fuzz_options.hpp"

namespace {

using ordinate::Scene;
namespace fuzz = ordinate::fuzz;
using fuzz::below;
using fuzz::Rng;

// Scenes up to this many phase-space unknowns are also built (materials evaluated,
// boundaries and terms decided) and their fields checked over time; larger ones would
// only measure the machine.
constexpr double kMaxBuiltUnknowns = 2e5;

const char* const kNumbers[] = {"inf",
                                "-inf",
                                "nan",
                                "1e308",
                                "-1e308",
                                "1e-320",
                                "0",
                                "-0.0",
                                "-1",
                                "2147483648",
                                "9223372036854775807",
                                "-9223372036854775808",
                                "1e10",
                                "3",
                                "0.5",
                                "1e-9",
                                "65536"};
const char* const kStrings[] = {"",
                                "../../etc/passwd",
                                "/dev/zero",
                                "a/b",
                                "..",
                                "<x>&\"'",
                                "\x01\x02",
                                "nan",
                                "t",
                                "1/0",
                                "x*y*z*nu*t",
                                "sqrt(-1)",
                                "1e308*1e308",
                                "_pi",
                                "mu + phi + ox",
                                "sin(1e300)",
                                "((((((((((x))))))))))",
                                "step",
                                "diamond",
                                "gmres",
                                "transient",
                                "si",
                                "box",
                                "sphere",
                                "reflective",
                                "periodic",
                                "vacuum"};
const char* const kHeaders[] = {
    "[problem]", "[grid]",   "[angles]",  "[frequency]",      "[[region]]", "[boundary]", "[time]",
    "[solver]",  "[output]", "[effects]", "[[output.probe]]", "[x]",        "[[grid]]"};

enum class Outcome { read, built, refused, failed };

/// The one thing every input goes through. `failure` says why when it fails.
Outcome fuzz_one(const std::string& text, const std::string& name, std::string& failure) {
  try {
    const Scene scene = ordinate::io::read_deck_text(text, name);
    double unknowns = static_cast<double>(scene.n_mu) * scene.n_phi *
                      static_cast<double>(scene.frequency_edges.size() - 1);
    for (std::size_t c : scene.cells) unknowns *= static_cast<double>(c);
    if (unknowns <= kMaxBuiltUnknowns) {
      const ordinate::Simulation sim(scene, 1);
      sim.check_fields_over_time(8);
      (void)sim.size();
      return Outcome::built;
    }
    return Outcome::read;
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

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

/// Spans [begin, end) of number literals (a digit run with sign, dot and exponent).
std::vector<std::pair<std::size_t, std::size_t>> numbers_in(const std::string& t) {
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  for (std::size_t i = 0; i < t.size();) {
    if (std::isdigit(static_cast<unsigned char>(t[i]))) {
      std::size_t b = i > 0 && (t[i - 1] == '-' || t[i - 1] == '+') ? i - 1 : i, e = i;
      while (e < t.size() &&
             (std::isdigit(static_cast<unsigned char>(t[e])) || t[e] == '.' || t[e] == 'e' ||
              t[e] == 'E' ||
              ((t[e] == '-' || t[e] == '+') && (t[e - 1] == 'e' || t[e - 1] == 'E'))))
        ++e;
      spans.push_back({b, e});
      i = e;
    } else {
      ++i;
    }
  }
  return spans;
}

/// Spans of the contents of "double-quoted" strings.
std::vector<std::pair<std::size_t, std::size_t>> strings_in(const std::string& t) {
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  for (std::size_t i = t.find('"'); i != std::string::npos;) {
    const std::size_t e = t.find('"', i + 1);
    if (e == std::string::npos) break;
    spans.push_back({i + 1, e});
    i = t.find('"', e + 1);
  }
  return spans;
}

void mutate(std::string& t, const std::vector<std::string>& seeds, Rng& rng) {
  switch (below(rng, 10)) {
    case 0:  // flip one bit
      if (!t.empty()) t[below(rng, t.size())] ^= static_cast<char>(1 << below(rng, 8));
      break;
    case 1: {  // insert random bytes
      std::string bytes(1 + below(rng, 8), '\0');
      for (char& c : bytes) c = static_cast<char>(below(rng, 256));
      t.insert(below(rng, t.size() + 1), bytes);
      break;
    }
    case 2: {  // delete or duplicate a range
      if (t.empty()) break;
      const std::size_t at = below(rng, t.size()),
                        n = 1 + below(rng, std::min<std::size_t>(64, t.size() - at));
      if (below(rng, 2))
        t.erase(at, n);
      else
        t.insert(at, t.substr(at, n));
      break;
    }
    case 3:
    case 4: {  // a number becomes an extreme value
      const auto spans = numbers_in(t);
      if (spans.empty()) break;
      const auto [b, e] = spans[below(rng, spans.size())];
      t.replace(b, e - b, kNumbers[below(rng, std::size(kNumbers))]);
      break;
    }
    case 5: {  // a string becomes a hostile one
      const auto spans = strings_in(t);
      if (spans.empty()) break;
      const auto [b, e] = spans[below(rng, spans.size())];
      t.replace(b, e - b, kStrings[below(rng, std::size(kStrings))]);
      break;
    }
    case 6: {  // delete, duplicate or swap lines
      auto lines = lines_of(t);
      if (lines.empty()) break;
      const std::size_t a = below(rng, lines.size()), b = below(rng, lines.size());
      const std::size_t how = below(rng, 3);
      if (how == 0)
        lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(a));
      else if (how == 1)
        lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(a), lines[b]);
      else
        std::swap(lines[a], lines[b]);
      t = joined(lines);
      break;
    }
    case 7: {  // splice a line from another seed
      auto lines = lines_of(t);
      const auto other = lines_of(seeds[below(rng, seeds.size())]);
      if (other.empty()) break;
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(below(rng, lines.size() + 1)),
                   other[below(rng, other.size())]);
      t = joined(lines);
      break;
    }
    case 8: {  // insert a table header
      auto lines = lines_of(t);
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(below(rng, lines.size() + 1)),
                   kHeaders[below(rng, std::size(kHeaders))]);
      t = joined(lines);
      break;
    }
    default: {  // a long run of one character (deep nesting, long keys)
      const char c = "[{(\"a9.\\"[below(rng, 8)];
      t.insert(below(rng, t.size() + 1), std::string(1 + below(rng, 4096), c));
      break;
    }
  }
}

std::string input(std::size_t k, std::uint64_t seed, const std::vector<std::string>& seeds) {
  Rng rng = fuzz::stream_of(seed, k);
  std::string t = seeds[below(rng, seeds.size())];
  const std::size_t n = 1 + below(rng, 4);
  for (std::size_t m = 0; m < n; ++m) mutate(t, seeds, rng);
  return t;
}

int usage() {
  std::fprintf(stderr,
               "usage: deck_fuzz [--inputs N] [--seed S] [--timeout SECONDS] [--only K] [--dump "
               "DIR] SEED_DIR...\n");
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  const fuzz::Options options = fuzz::parse_options(argc, argv, 1);
  if (!options.valid) return usage();
  const std::uint64_t seed = options.seed;
  const std::string& dump = options.dump;
  std::vector<std::filesystem::path> dirs(options.operands.begin(), options.operands.end());
  std::vector<std::string> seeds;
  std::filesystem::path home;  // the fuzzed decks "live" in the first seed directory
  for (const auto& d : dirs)
    for (const auto& entry : std::filesystem::recursive_directory_iterator(d))
      if (entry.is_regular_file() && entry.path().extension() == ".toml") {
        std::ifstream in(entry.path());
        seeds.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
        if (home.empty()) home = entry.path().parent_path();
      }
  if (seeds.empty()) return usage();
  std::sort(seeds.begin(), seeds.end());  // directory order is not portable
  const std::string name = (home / "fuzz_input.toml").string();
  std::size_t refused = 0, failed = 0, built = 0;
  double slowest = 0.0;
  std::size_t slowest_input = 0;
  const auto start = std::chrono::steady_clock::now();
  const std::size_t first = options.first(), last = options.last();
  for (std::size_t k = first; k < last; ++k) {
    const std::string text = input(k, seed, seeds);
    if (!dump.empty())
      std::ofstream(std::filesystem::path(dump) / ("input_" + std::to_string(k) + ".toml")) << text;
    const auto t0 = std::chrono::steady_clock::now();
    std::string failure;
    const Outcome outcome =
        fuzz::with_hang_alarm(k, options.timeout, [&] { return fuzz_one(text, name, failure); });
    if (outcome == Outcome::failed) {
      std::fprintf(stderr, "FAIL input %zu (seed %llu): %s\n", k,
                   static_cast<unsigned long long>(seed), failure.c_str());
      ++failed;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (s > slowest) slowest = s, slowest_input = k;
    refused += outcome == Outcome::refused;
    built += outcome == Outcome::built;
  }
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::size_t n = last - first;
  std::printf(
      "deck_fuzz: %zu inputs from %zu seeds (seed %llu): %zu read (%zu of them built), %zu refused "
      "(deck or field errors), "
      "%zu failed; "
      "%.1f s, %.0f inputs/s, slowest input %zu at %.3f s\n",
      n, seeds.size(), static_cast<unsigned long long>(seed), n - refused - failed, built, refused,
      failed, total, static_cast<double>(n) / total, slowest_input, slowest);
  return failed == 0 ? 0 : 1;
}
