#pragma once
// What the seeded fuzzers share (deck_fuzz, file_fuzz): the random stream, the options
// --inputs, --seed, --timeout, --only and --dump, and the alarm that reports a hang.
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace ordinate::fuzz {

using Rng = std::mt19937_64;

inline std::size_t below(Rng& rng, std::size_t n) {
  return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
}

/// Input K of seed S: the same stream on every machine.
inline Rng stream_of(std::uint64_t seed, std::size_t k) {
  return Rng(seed * 0x9E3779B97F4A7C15ull + k);
}

struct Options {
  std::size_t inputs = 10000, only = static_cast<std::size_t>(-1);
  std::uint64_t seed = 1;
  unsigned timeout = 10;
  std::string dump;
  std::vector<std::string> operands;  // what is not an option
  bool valid = true;
  std::size_t first() const { return only == static_cast<std::size_t>(-1) ? 0 : only; }
  std::size_t last() const { return only == static_cast<std::size_t>(-1) ? inputs : only + 1; }
};

inline Options parse_options(int argc, char** argv, int from) {
  Options o;
  for (int i = from; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--inputs" && has_value)
      o.inputs = std::stoull(argv[++i]);
    else if (a == "--seed" && has_value)
      o.seed = std::stoull(argv[++i]);
    else if (a == "--timeout" && has_value)
      o.timeout = static_cast<unsigned>(std::stoul(argv[++i]));
    else if (a == "--only" && has_value)
      o.only = std::stoull(argv[++i]);
    else if (a == "--dump" && has_value)
      o.dump = argv[++i];
    else if (!a.empty() && a[0] == '-')
      o.valid = false;
    else
      o.operands.push_back(a);
  }
  return o;
}

/// The input running, for the hang report.
inline volatile std::size_t current_input = 0;

/// SIGALRM: names the input that ran past --timeout and exits 1 (only write and _exit:
/// what a signal handler may call).
inline void report_hang(int) {
  char digits[24];
  int n = 0;
  std::size_t k = current_input;
  do digits[n++] = static_cast<char>('0' + k % 10), k /= 10;
  while (k > 0 && n < 24);
  const char head[] = "FAIL input ", tail[] = ": ran past the time limit (a hang)\n";
  (void)!write(STDERR_FILENO, head, sizeof head - 1);
  while (n > 0) (void)!write(STDERR_FILENO, &digits[--n], 1);
  (void)!write(STDERR_FILENO, tail, sizeof tail - 1);
  _exit(1);
}

/// Runs fn() with the hang alarm armed for `seconds`.
template <class Fn>
auto with_hang_alarm(std::size_t input, unsigned seconds, Fn&& fn) {
  current_input = input;
  std::signal(SIGALRM, report_hang);
  alarm(seconds);
  auto outcome = fn();
  alarm(0);
  return outcome;
}

}  // namespace ordinate::fuzz
