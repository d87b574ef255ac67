#include "solver/io/checkpoint.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <stdexcept>
#include <type_traits>

#include "solver/io/atomic_file.hpp"
#include "solver/io/build_id.hpp"

namespace ordinate::io {

namespace {

constexpr char kMagic[8] = {'O', 'R', 'D', 'C', 'K', 'P', 'T', '2'};
static_assert(std::is_trivially_copyable_v<Balance> && std::is_trivially_copyable_v<StepSummary>);

/// 64-bit FNV-1a: any changed byte changes it (a checksum, not a defence against forgery;
/// validate_checkpoint checks what a crafted file could still get wrong).
constexpr std::uint64_t kOffsetBasis = 14695981039346656037ull;
std::uint64_t fnv1a(const char* p, std::size_t n, std::uint64_t h) {
  for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(p[i])) * 1099511628211ull;
  return h;
}

class Writer {
 public:
  template <class T>
  void value(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T>
  void values(const std::vector<T>& v) {
    value(static_cast<std::uint64_t>(v.size()));
    out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void text(const std::string& s) {
    value(static_cast<std::uint64_t>(s.size()));
    out_ += s;
  }
  const std::string& bytes() const { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(std::string bytes, std::string file) : in_(std::move(bytes)), file_(std::move(file)) {}
  template <class T>
  T value() {
    T v;
    take(&v, sizeof v);
    return v;
  }
  template <class T>
  std::vector<T> values() {
    const auto n = value<std::uint64_t>();
    if (n > (in_.size() - at_) / sizeof(T)) fail("truncated");
    std::vector<T> v(n);
    take(v.data(), n * sizeof(T));
    return v;
  }
  std::string text() {
    const auto n = value<std::uint64_t>();
    if (n > in_.size() - at_) fail("truncated");
    std::string s = in_.substr(at_, n);
    at_ += n;
    return s;
  }
  bool done() const { return at_ == in_.size(); }
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error(file_ + " is not a usable checkpoint: " + why);
  }

 private:
  void take(void* p, std::size_t n) {
    if (n > in_.size() - at_) fail("truncated");
    if (n == 0) return;  // an empty vector's data() may be null: no memcpy from or to it
    std::memcpy(p, in_.data() + at_, n);
    at_ += n;
  }
  std::string in_, file_;
  std::size_t at_ = 0;
};

}  // namespace

std::string run_fingerprint(const Scene& scene, const std::vector<std::string>& overrides,
                            std::size_t unknowns, int steps, double step_length, int threads) {
  std::string text = scene.deck_text;
  if (text.empty()) {
    std::ifstream in(scene.deck_path, std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  for (const std::string& o : overrides) text += "\n--set " + o;
  // The image fields as read (a replaced .vti changes them, the deck's text does not).
  std::uint64_t images = kOffsetBasis;
  for (const RegionSpec& r : scene.regions)
    for (const auto* f : {&r.sigma_a, &r.sigma_s, &r.source, &r.temperature, &r.eta})
      if (*f && (*f)->sampled) {
        const std::vector<double>& v = (*f)->sampled->values;
        images = fnv1a(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double), images);
      }
  char buf[240];
  std::snprintf(
      buf, sizeof buf,
      "deck %016zx, images %016llx, %zu unknowns, %d steps of %.17g, %d threads, build %s",
      std::hash<std::string>{}(text), static_cast<unsigned long long>(images), unknowns, steps,
      step_length, threads, build_commit());
  return buf;
}

/// NAME_<digits>.vti or .pvti: a time level this run writes, in its own directory.
static bool own_time_level(const std::string& file, const std::string& name) {
  const std::string prefix = name + "_";
  if (file.compare(0, prefix.size(), prefix) != 0) return false;
  const std::size_t dot = file.find('.', prefix.size());
  if (dot == std::string::npos || dot == prefix.size() ||
      file.find_first_not_of("0123456789", prefix.size()) != dot)
    return false;
  const std::string extension = file.substr(dot);
  return extension == ".vti" || extension == ".pvti";
}

bool written_by_ordinate(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  char mark[7] = {};
  in.read(mark, 7);
  return in && std::memcmp(mark, kMagic, 7) == 0;
}

void validate_checkpoint(const Checkpoint& c, const std::string& name, int steps,
                         std::size_t unknowns, std::size_t moments, std::size_t probes,
                         double start, double end) {
  const auto refuse = [](const std::string& why) {
    throw std::runtime_error("the checkpoint does not fit this run: " + why);
  };
  const int step = c.state.step;
  if (step < 1 || step > steps)
    refuse("its step " + std::to_string(step) + " is outside 1.." + std::to_string(steps));
  if (c.record.history.size() != static_cast<std::size_t>(step))
    refuse("its record holds " + std::to_string(c.record.history.size()) + " steps, not " +
           std::to_string(step));
  double previous = start;
  for (const StepSummary& h : c.record.history) {
    if (!(h.time > previous) || h.time > end + 1e-9 * std::abs(end - start))
      refuse("its step times do not advance from start to end");
    previous = h.time;
  }
  if (c.state.psi.size() != unknowns || c.state.psi_previous.size() != unknowns)
    refuse("its radiance has " + std::to_string(c.state.psi.size()) + " values, not " +
           std::to_string(unknowns));
  for (const auto* v : {&c.state.psi, &c.state.psi_previous, &c.last_moments})
    for (double x : *v)
      if (!std::isfinite(x)) refuse("its radiance or moments are not finite");
  if (c.last_moments.size() != moments) refuse("its last moments do not fit the grid");
  double level_time = start - 1.0;
  for (const auto& [t, file] : c.pvd) {
    if (!(t > level_time) || t > previous) refuse("its time levels are not in order");
    level_time = t;
    if (!own_time_level(file, name))
      refuse("it lists \"" + file + "\", not one of this run's time levels");
  }
  previous = start - 1.0;
  for (const ProbeSample& s : c.series) {
    if (s.values.size() != 5 * probes) refuse("its probe series are ragged");
    if (!(s.time > previous)) refuse("its probe series times are not in order");
    previous = s.time;
  }
  if (c.series.size() > c.record.history.size() + 1)
    refuse("its probe series is longer than its steps");
}

void write_checkpoint(const std::filesystem::path& file, const Checkpoint& c) {
  Writer w;
  for (char m : kMagic) w.value(m);
  w.text(c.fingerprint);
  w.value(c.state.step);
  w.values(c.state.psi);
  w.values(c.state.psi_previous);
  w.values(c.record.output_times);
  w.values(c.record.history);
  w.value(c.record.sweep_seconds);
  w.value(c.record.dsa_seconds);
  w.value(c.record.sweeps);
  w.value(static_cast<std::uint64_t>(c.pvd.size()));
  for (const auto& [t, f] : c.pvd) {
    w.value(t);
    w.text(f);
  }
  w.value(static_cast<std::uint64_t>(c.series.size()));
  for (const ProbeSample& s : c.series) {
    w.value(s.time);
    w.values(s.values);
  }
  w.values(c.last_moments);
  w.value(c.last_balance);
  // The checksum of everything before it, so that any changed byte is found.
  const std::string& bytes = w.bytes();
  w.value(fnv1a(bytes.data(), bytes.size(), kOffsetBasis));
  write_file_atomically(file, w.bytes());
}

Checkpoint read_checkpoint(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw std::runtime_error("no checkpoint " + file.string() +
                             " (output.checkpoint_every writes one)");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  {
    Reader head(bytes.substr(0, sizeof kMagic), file.string());
    for (char m : kMagic)
      if (head.value<char>() != m) head.fail("not written by this version of Ordinate");
  }
  std::uint64_t stored = 0;
  if (bytes.size() < sizeof kMagic + sizeof stored) Reader(bytes, file.string()).fail("truncated");
  std::memcpy(&stored, bytes.data() + bytes.size() - sizeof stored, sizeof stored);
  bytes.resize(bytes.size() - sizeof stored);
  if (fnv1a(bytes.data(), bytes.size(), kOffsetBasis) != stored)
    Reader(bytes, file.string())
        .fail("its checksum does not match: the file was changed or damaged");
  Reader r(std::move(bytes), file.string());
  for (char m : kMagic) (void)m, r.value<char>();
  Checkpoint c;
  c.fingerprint = r.text();
  c.state.step = r.value<int>();
  c.state.psi = r.values<double>();
  c.state.psi_previous = r.values<double>();
  c.record.output_times = r.values<double>();
  c.record.history = r.values<StepSummary>();
  for (const StepSummary& h : c.record.history) {
    // A bool holds 0 or 1; any other byte there is a damaged record (and reading it UB).
    unsigned char flag = 0;
    std::memcpy(&flag, &h.converged, 1);
    if (flag > 1) r.fail("its step records are damaged");
  }
  c.record.sweep_seconds = r.value<double>();
  c.record.dsa_seconds = r.value<double>();
  c.record.sweeps = r.value<int>();
  const auto levels = r.value<std::uint64_t>();
  for (std::uint64_t i = 0; i < levels; ++i) {
    const double t = r.value<double>();
    c.pvd.emplace_back(t, r.text());
  }
  const auto samples = r.value<std::uint64_t>();
  for (std::uint64_t i = 0; i < samples; ++i) {
    ProbeSample s;
    s.time = r.value<double>();
    s.values = r.values<double>();
    c.series.push_back(std::move(s));
  }
  c.last_moments = r.values<double>();
  c.last_balance = r.value<Balance>();
  if (!r.done()) r.fail("trailing bytes");
  return c;
}

}  // namespace ordinate::io
