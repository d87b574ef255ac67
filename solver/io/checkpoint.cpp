#include "solver/io/checkpoint.hpp"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <stdexcept>
#include <type_traits>

#include "solver/io/atomic_file.hpp"

namespace ordinate::io {

namespace {

constexpr char kMagic[8] = {'O', 'R', 'D', 'C', 'K', 'P', 'T', '1'};
static_assert(std::is_trivially_copyable_v<Balance> && std::is_trivially_copyable_v<StepSummary>);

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
    std::memcpy(p, in_.data() + at_, n);
    at_ += n;
  }
  std::string in_, file_;
  std::size_t at_ = 0;
};

}  // namespace

std::string run_fingerprint(const std::string& deck_path, const std::vector<std::string>& overrides,
                            std::size_t unknowns, int steps, double step_length, int threads) {
  std::ifstream in(deck_path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const std::string& o : overrides) text += "\n--set " + o;
  char buf[160];
  std::snprintf(buf, sizeof buf, "deck %016zx, %zu unknowns, %d steps of %.17g, %d threads",
                std::hash<std::string>{}(text), unknowns, steps, step_length, threads);
  return buf;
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
  write_file_atomically(file, w.bytes());
}

Checkpoint read_checkpoint(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw std::runtime_error("no checkpoint " + file.string() +
                             " (output.checkpoint_every writes one)");
  Reader r(std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()),
           file.string());
  for (char m : kMagic)
    if (r.value<char>() != m) r.fail("not written by this version of Ordinate");
  Checkpoint c;
  c.fingerprint = r.text();
  c.state.step = r.value<int>();
  c.state.psi = r.values<double>();
  c.state.psi_previous = r.values<double>();
  c.record.output_times = r.values<double>();
  c.record.history = r.values<StepSummary>();
  c.record.sweep_seconds = r.value<double>();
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
