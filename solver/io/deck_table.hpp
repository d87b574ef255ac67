#pragma once
// The deck reader's parts (solver/io/deck_reader.cpp reads a deck with them): the table
// reader that validates each key and names its line, the field and expression checks,
// and one reader per deck section. Internal to solver/io.

#include <toml++/toml.h>

#include <algorithm>
#include <cstddef>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "solver/io/deck_reader.hpp"

namespace ordinate::io::deck {

/// Levenshtein distance: the closest known key is suggested for a misspelt one.
std::size_t edit_distance(const std::string& a, const std::string& b);

/// The deck's path and the --set overrides applied to it: a node copied in from an
/// override has no source line, so its origin is the override's text.
struct DeckContext {
  std::string path;
  std::vector<std::string> overrides;

  /// Where a node came from: "deck.toml:12" or "--set key=value".
  std::string where(const toml::source_region& s, const std::string& full_key) const {
    if (s.begin.line > 0) return (s.path ? *s.path : path) + ":" + std::to_string(s.begin.line);
    for (const auto& o : overrides) {
      // region.2.sigma_a overrides the key region.sigma_a of the second [[region]].
      std::string key, segment;
      std::stringstream parts(o.substr(0, o.find('=')));
      while (std::getline(parts, segment, '.'))
        if (segment.empty() || !std::all_of(segment.begin(), segment.end(),
                                            [](char c) { return c >= '0' && c <= '9'; }))
          key += (key.empty() ? "" : ".") + segment;
      if (key == full_key || full_key.rfind(key, 0) == 0) return "--set " + o;
    }
    return path;
  }
};

/// Reads one table against the keys it may hold; every accessor names the key's line.
class TableReader {
 public:
  TableReader(const toml::table& t, std::string prefix, const DeckContext& file)
      : table_(t), prefix_(std::move(prefix)), file_(file) {}

  [[noreturn]] void fail(const toml::node& n, const std::string& key,
                         const std::string& msg) const {
    throw DeckError(file_.where(n.source(), prefix_ + key) + ": key '" + prefix_ + key +
                    "': " + msg);
  }
  /// For a key that may be absent (its default then failed a check against another key):
  /// the message names the table's line instead.
  [[noreturn]] void fail(const toml::node* n, const std::string& key,
                         const std::string& msg) const {
    if (n) fail(*n, key, msg);
    throw DeckError(file_.where(table_.source(), prefix_ + key) + ": key '" + prefix_ + key +
                    "' (not set, default used): " + msg);
  }
  [[noreturn]] void fail_table(const std::string& msg) const {
    throw DeckError(file_.where(table_.source(), prefix_) + ": [" +
                    prefix_.substr(0, prefix_.size() ? prefix_.size() - 1 : 0) + "]: " + msg);
  }

  /// Rejects any key outside `allowed`, suggesting the nearest valid one.
  void allow_only(const std::vector<std::string>& allowed) const {
    for (auto&& [key, node] : table_) {
      const std::string k(key.str());
      if (std::find(allowed.begin(), allowed.end(), k) != allowed.end()) continue;
      std::string best;
      std::size_t best_d = 1000;
      for (const auto& a : allowed) {
        const std::size_t d = edit_distance(k, a);
        if (d < best_d) best_d = d, best = a;
      }
      std::string msg = "unknown key";
      if (!best.empty()) msg += "; did you mean '" + prefix_ + best + "'?";
      throw DeckError(
          file_.where(key.source().begin.line ? key.source() : node.source(), prefix_ + k) +
          ": key '" + prefix_ + k + "': " + msg);
    }
  }

  const toml::node* get(const std::string& key) const { return table_.get(key); }
  bool has(const std::string& key) const { return table_.contains(key); }

  /// Every number of a deck goes through here: inf and nan are refused where they are
  /// written, never carried into a run.
  double number(const toml::node& n, const std::string& key) const {
    if (auto v = n.as_floating_point()) {
      if (!std::isfinite(v->get()))
        fail(n, key, "must be a finite number, got " + std::to_string(v->get()));
      return v->get();
    }
    if (auto v = n.as_integer()) return static_cast<double>(v->get());
    fail(n, key, "expected a number, got " + type_name(n));
  }
  double number(const std::string& key, double fallback) const {
    const toml::node* n = get(key);
    return n ? number(*n, key) : fallback;
  }
  double positive(const std::string& key, double fallback) const {
    const double v = number(key, fallback);
    if (!(v > 0.0) || !std::isfinite(v)) fail(get(key), key, "must be a positive finite number");
    return v;
  }
  long long integer(const std::string& key, long long fallback, long long lo, long long hi) const {
    const toml::node* n = get(key);
    if (!n) return fallback;
    auto v = n->as_integer();
    if (!v) fail(*n, key, "expected an integer, got " + type_name(*n));
    if (v->get() < lo || v->get() > hi)
      fail(*n, key,
           "value " + std::to_string(v->get()) + " out of range [" + std::to_string(lo) + ", " +
               std::to_string(hi) + "]");
    return v->get();
  }
  bool boolean(const std::string& key, bool fallback) const {
    const toml::node* n = get(key);
    if (!n) return fallback;
    auto v = n->as_boolean();
    if (!v) fail(*n, key, "expected true or false, got " + type_name(*n));
    return v->get();
  }
  std::string string(const std::string& key, const std::string& fallback) const {
    const toml::node* n = get(key);
    if (!n) return fallback;
    auto v = n->as_string();
    if (!v) fail(*n, key, "expected a string, got " + type_name(*n));
    return v->get();
  }
  std::string choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& options) const {
    const std::string v = string(key, fallback);
    if (std::find(options.begin(), options.end(), v) != options.end()) return v;
    std::string list;
    for (const auto& o : options) list += (list.empty() ? "\"" : ", \"") + o + "\"";
    fail(get(key), key, "\"" + v + "\" is not one of " + list);
  }
  std::vector<double> numbers(const toml::node& n, const std::string& key) const {
    auto arr = n.as_array();
    if (!arr) fail(n, key, "expected an array of numbers, got " + type_name(n));
    std::vector<double> out;
    for (const auto& el : *arr) out.push_back(number(el, key));
    return out;
  }
  std::vector<double> numbers(const std::string& key) const {
    const toml::node* n = get(key);
    if (!n) fail_table("missing key '" + key + "'");
    return numbers(*n, key);
  }
  /// A point of the grid's dimension, padded with zeros to three components.
  glm::dvec3 point(const toml::node& n, const std::string& key, int dimension) const {
    const auto v = numbers(n, key);
    if (static_cast<int>(v.size()) != dimension)
      fail(n, key,
           "expected " + std::to_string(dimension) + " components (the grid is " +
               std::to_string(dimension) + "D), got " + std::to_string(v.size()));
    glm::dvec3 p(0.0);
    for (int a = 0; a < dimension; ++a) p[a] = v[a];
    return p;
  }
  glm::dvec3 point(const std::string& key, int dimension) const {
    const toml::node* n = get(key);
    if (!n) fail_table("missing key '" + key + "'");
    return point(*n, key, dimension);
  }

  static std::string type_name(const toml::node& n) {
    std::ostringstream s;
    s << n.type();
    return s.str();
  }
  const std::string& prefix() const { return prefix_; }
  const DeckContext& file() const { return file_; }
  const toml::table& table() const { return table_; }

 private:
  const toml::table& table_;
  std::string prefix_;
  const DeckContext& file_;
};

/// The variables of a direction-dependent field.
inline const std::vector<std::string> kDirection{"mu", "phi", "ox", "oy", "oz"};

/// root[name] as a table (an empty one where absent); anything else is an error.
const toml::table& subtable(const toml::table& root, const std::string& name,
                            const DeckContext& file);
/// Checks that an expression compiles and evaluates with the variables a field may use
/// (x, y, z, nu and `extra`); returns the variables it uses.
std::set<std::string> check_expression(const std::string& expr, const TableReader& r,
                                       const toml::node& n, const std::string& key,
                                       const std::vector<std::string>& extra);
/// { vti = "file.vti", array = "name", sampling = "nearest" | "trilinear" }: an image's
/// cell data (sampled at cell centres) or point data, the path relative to the deck.
std::shared_ptr<const SampledField> sampled_field(const TableReader& r, const toml::table& t,
                                                  const std::string& key);
/// A material field: a number, an expression or an image (sampled_field).
FieldSpec field(const TableReader& r, const std::string& key, const std::string& origin,
                const std::vector<std::string>& extra = {});

// One reader per deck section: each validates its keys and fills its part of the Scene
// (solver/io/deck_sections.cpp, and read_solver / read_output in deck_reader.cpp).
void read_problem(const toml::table& root, const DeckContext& file, Scene& s);
void read_grid(const toml::table& root, const DeckContext& file, Scene& s);
void read_parallel(const toml::table& root, const DeckContext& file, Scene& s);
void read_angles(const toml::table& root, const DeckContext& file, Scene& s);
void read_frequency(const toml::table& root, const DeckContext& file, Scene& s);
ShapeSpec read_shape(const TableReader& r, int dimension);
void read_regions(const toml::table& root, const DeckContext& file, Scene& s);
void read_boundary(const toml::table& root, const DeckContext& file, Scene& s);
void read_time(const toml::table& root, const DeckContext& file, Scene& s);
void read_solver(const toml::table& root, const DeckContext& file, Scene& s);
void read_output(const toml::table& root, const DeckContext& file, Scene& s);

}  // namespace ordinate::io::deck
