#include "solver/io/deck_reader.hpp"

#include <muParser.h>
#include <toml++/toml.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkXMLImageDataReader.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace ordinate::io {
namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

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

const toml::table& subtable(const toml::table& root, const std::string& name,
                            const DeckContext& file) {
  static const toml::table empty;
  const toml::node* n = root.get(name);
  if (!n) return empty;
  if (auto t = n->as_table()) return *t;
  throw DeckError(file.where(n->source(), name) + ": key '" + name + "': expected a table [" +
                  name + "]");
}

/// Checks that an expression compiles and evaluates with the variables a field may use
/// (x, y, z, nu and `extra`); returns the variables it uses.
std::set<std::string> check_expression(const std::string& expr, const TableReader& r,
                                       const toml::node& n, const std::string& key,
                                       const std::vector<std::string>& extra) {
  std::vector<std::string> names{"x", "y", "z", "nu"};
  names.insert(names.end(), extra.begin(), extra.end());
  try {
    mu::Parser p;
    std::vector<double> vars(names.size(), 0.3);
    for (std::size_t i = 0; i < names.size(); ++i) p.DefineVar(names[i], &vars[i]);
    p.SetExpr(expr);
    (void)p.Eval();
    std::set<std::string> used;
    for (const auto& [name, ptr] : p.GetUsedVar()) used.insert(name);
    return used;
  } catch (const mu::Parser::exception_type& e) {
    std::string list;
    for (const auto& v : names) list += (list.empty() ? "" : ", ") + v;
    r.fail(n, key, "bad expression \"" + expr + "\": " + e.GetMsg() + " (variables: " + list + ")");
  }
}

const std::vector<std::string> kDirection{"mu", "phi", "ox", "oy", "oz"};

/// The most points a field image may have: VTK allocates what the header claims before
/// it reads the data, so a tiny file claiming 10^12 points would exhaust the machine.
constexpr double kMaxImagePoints = 1e8;

/// Reads the image's WholeExtent from its XML header and refuses one that is malformed
/// or larger than kMaxImagePoints, before VTK sees the file.
template <class Fail>
void check_image_header(const std::filesystem::path& path, Fail&& fail) {
  std::ifstream in(path, std::ios::binary);
  std::string head(65536, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const std::size_t at = head.find("WholeExtent=\"");
  if (head.find("ImageData") == std::string::npos || at == std::string::npos)
    fail(path.string() + " is not a VTK ImageData (.vti) file: no WholeExtent in its header");
  std::istringstream extent(head.substr(at + 13, head.find('"', at + 13) - at - 13));
  double points = 1.0;
  for (int a = 0; a < 3; ++a) {
    long long lo = 0, hi = 0;
    if (!(extent >> lo >> hi) || hi < lo)
      fail(path.string() + ": malformed WholeExtent in its header");
    points *= static_cast<double>(hi - lo) + 1.0;
  }
  if (points > kMaxImagePoints)
    fail(path.string() + ": its header claims " + std::to_string(points) +
         " points, more than the limit of " +
         std::to_string(static_cast<long long>(kMaxImagePoints)));
}

/// { vti = "file.vti", array = "name", sampling = "nearest" | "trilinear" }: an image's
/// cell data (sampled at cell centres) or point data, the path relative to the deck.
std::shared_ptr<const SampledField> sampled_field(const TableReader& r, const toml::table& t,
                                                  const std::string& key) {
  TableReader s(t, r.prefix() + key + ".", r.file());
  s.allow_only({"vti", "array", "sampling"});
  const std::string file = s.string("vti", "");
  if (file.empty()) s.fail_table("missing key 'vti' (the image file)");
  const std::string name = s.string("array", "eta");
  const bool trilinear = s.choice("sampling", "trilinear", {"nearest", "trilinear"}) == "trilinear";
  // Resolved relative to the deck. An image outside the deck's directory gets one message
  // for every way it can fail, so that a deck from elsewhere cannot probe which files
  // exist on the machine; inside it, the message says exactly what is wrong.
  namespace fs = std::filesystem;
  std::error_code dir_error, path_error, ec;
  const fs::path deck_dir =
      fs::weakly_canonical(fs::absolute(fs::path(r.file().path)).parent_path(), dir_error);
  const fs::path path = fs::path(r.file().path).parent_path() / file;
  const fs::path resolved = fs::weakly_canonical(fs::absolute(path), path_error);
  const bool inside =
      !dir_error && !path_error &&
      std::mismatch(deck_dir.begin(), deck_dir.end(), resolved.begin(), resolved.end()).first ==
          deck_dir.end();
  auto fail_image = [&](const toml::node& at, const std::string& which, const std::string& why) {
    s.fail(
        at, which,
        inside
            ? why
            : "'" + file +
                  "' is outside the deck's directory and cannot be used as a field image (missing, "
                  "unreadable, not a regular file, or not a VTK ImageData within the limits); "
                  "images in the "
                  "deck's directory or below get a precise diagnosis");
  };
  const toml::node& vti = *s.get("vti");
  if (!fs::exists(path, ec)) fail_image(vti, "vti", "no such file: " + path.string());
  if (!fs::is_regular_file(path, ec))
    fail_image(vti, "vti",
               path.string() + " is not a regular file (a FIFO, device or directory is refused)");
  check_image_header(path, [&](const std::string& why) { fail_image(vti, "vti", why); });
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(path.string().c_str());
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  if (!image || image->GetNumberOfPoints() == 0)
    fail_image(vti, "vti", "cannot read " + path.string() + " as image data");
  vtkDataArray* cells = image->GetCellData()->GetArray(name.c_str());
  vtkDataArray* points = cells ? nullptr : image->GetPointData()->GetArray(name.c_str());
  vtkDataArray* array = cells ? cells : points;
  if (!array || array->GetNumberOfComponents() != 1)
    fail_image(s.get("array") ? *s.get("array") : vti, "array",
               "no scalar array '" + name + "' in " + path.string());
  auto out = std::make_shared<SampledField>();
  int dims[3];
  double origin[3], spacing[3];
  image->GetDimensions(dims);
  image->GetOrigin(origin);
  image->GetSpacing(spacing);
  for (int a = 0; a < 3; ++a) {
    const int n = cells ? std::max(dims[a] - 1, 1) : dims[a];
    out->count[a] = static_cast<std::size_t>(n);
    out->spacing[a] = spacing[a];
    out->first[a] = origin[a] + (cells && dims[a] > 1 ? 0.5 * spacing[a] : 0.0);
  }
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(origin[a]) || !std::isfinite(spacing[a]) || !(spacing[a] > 0.0))
      fail_image(vti, "vti", path.string() + ": origin and spacing must be finite, spacing > 0");
  out->trilinear = trilinear;
  for (vtkIdType i = 0; i < array->GetNumberOfTuples(); ++i) {
    out->values.push_back(array->GetComponent(i, 0));
    if (!std::isfinite(out->values.back()))
      fail_image(vti, "vti",
                 path.string() + ": array '" + name + "' holds a value that is not finite");
  }
  return out;
}

FieldSpec field(const TableReader& r, const std::string& key, const std::string& origin,
                const std::vector<std::string>& extra = {}) {
  const toml::node& n = *r.get(key);
  FieldSpec f;
  f.origin = r.file().where(n.source(), r.prefix() + key) + " (" + origin + ", " + key + ")";
  if (auto t = n.as_table()) {
    f.sampled = sampled_field(r, *t, key);
    return f;
  }
  if (auto s = n.as_string()) {
    f.expression = s->get();
    const auto used = check_expression(f.expression, r, n, key, extra);
    f.directional = std::any_of(kDirection.begin(), kDirection.end(),
                                [&](const std::string& v) { return used.count(v); });
    f.time_dependent = used.count("t") > 0;
    f.frequency_dependent = used.count("nu") > 0;
  } else {
    f.constant = r.number(n, key);
    if (!std::isfinite(f.constant)) r.fail(n, key, "must be finite");
  }
  return f;
}

void read_problem(const toml::table& root, const DeckContext& file, Scene& s) {
  TableReader r(subtable(root, "problem", file), "problem.", file);
  r.allow_only({"name", "mode", "units"});
  // The name becomes file names (NAME.pvd, NAME_0000.vti) and XML attributes: a name
  // taken from the deck's file name keeps only plain characters, a given one must be plain.
  auto plain_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  };
  for (char& c : s.name)
    if (!plain_char(c)) c = '_';
  s.name = r.string("name", s.name);
  const bool plain = !s.name.empty() && s.name.size() <= 100 && s.name != "." && s.name != ".." &&
                     std::all_of(s.name.begin(), s.name.end(), plain_char);
  if (!plain && r.has("name"))
    r.fail(r.get("name"), "name",
           "\"" + s.name.substr(0, 100) +
               "\" is not a plain file name: use 1 to 100 letters, digits, '_', '-' or '.'");
  if (s.name.empty() || s.name.find_first_of("/\\") != std::string::npos)
    r.fail(r.get("name"), "name", "must be a non-empty file stem without slashes");
  s.time.transient = r.choice("mode", "steady", {"steady", "transient"}) == "transient";
  s.units = r.choice("units", "natural", {"natural", "si"}) == "si" ? Units::si : Units::natural;
}

void read_grid(const toml::table& root, const DeckContext& file, Scene& s) {
  if (!root.contains("grid")) throw DeckError(file.path + ":1: missing table [grid]");
  TableReader r(subtable(root, "grid", file), "grid.", file);
  r.allow_only({"cells", "lower", "upper"});
  const toml::node* cn = r.get("cells");
  if (!cn) r.fail_table("missing key 'cells'");
  auto arr = cn->as_array();
  if (!arr || arr->empty() || arr->size() > 3)
    r.fail(*cn, "cells", "expected an array of 1, 2 or 3 integers");
  s.dimension = static_cast<int>(arr->size());
  for (int a = 0; a < s.dimension; ++a) {
    auto v = (*arr)[a].as_integer();
    if (!v || v->get() < 1 || v->get() > 100000)
      r.fail(*cn, "cells", "entries must be integers in [1, 100000]");
    s.cells[a] = static_cast<std::size_t>(v->get());
  }
  const glm::dvec3 lo = r.point("lower", s.dimension), hi = r.point("upper", s.dimension);
  for (int a = 0; a < s.dimension; ++a) {
    if (!(hi[a] > lo[a]))
      r.fail(r.get("upper"), "upper", "each component must exceed grid.lower's");
    s.lower[a] = lo[a];
    s.upper[a] = hi[a];
  }
}

/// [parallel] ranks = [px, py, pz]: the process grid of a run under mpirun (one entry per
/// grid axis; each at most that axis's cells). Whether it matches the rank count is
/// known only when the run starts (solver/linear/decomposition.hpp). pipeline_items: the
/// sweep's items between messages (0: a whole direction group); pipeline_slabs: slabs of
/// the last axis swept in turn, each sent on.
void read_parallel(const toml::table& root, const DeckContext& file, Scene& s) {
  TableReader r(subtable(root, "parallel", file), "parallel.", file);
  r.allow_only({"ranks", "pipeline_items", "pipeline_slabs"});
  if (const toml::node* p = r.get("pipeline_items")) {
    auto v = p->as_integer();
    if (!v || v->get() < 0 || v->get() > 1000000)
      r.fail(*p, "pipeline_items",
             "expected an integer from 0 (a whole direction group per message) to 1000000");
    s.pipeline_items = static_cast<int>(v->get());
  }
  if (const toml::node* p = r.get("pipeline_slabs")) {
    auto v = p->as_integer();
    if (!v || v->get() < 1 || v->get() > 1000000)
      r.fail(*p, "pipeline_slabs", "expected an integer from 1 (no slabs) to 1000000");
    s.pipeline_slabs = static_cast<int>(v->get());
  }
  const toml::node* n = r.get("ranks");
  if (!n) return;
  auto arr = n->as_array();
  if (!arr || static_cast<int>(arr->size()) != s.dimension)
    r.fail(
        *n, "ranks",
        "expected an array of " + std::to_string(s.dimension) + " integer(s), one per grid axis");
  for (int a = 0; a < s.dimension; ++a) {
    auto v = (*arr)[static_cast<std::size_t>(a)].as_integer();
    if (!v || v->get() < 1 ||
        static_cast<std::size_t>(v->get()) > s.cells[static_cast<std::size_t>(a)])
      r.fail(*n, "ranks",
             "entry " + std::to_string(a) + " must be an integer from 1 to grid.cells's (" +
                 std::to_string(s.cells[static_cast<std::size_t>(a)]) + ")");
    s.process_grid[static_cast<std::size_t>(a)] = static_cast<int>(v->get());
  }
  s.process_grid_where = file.where(n->source(), "parallel.ranks") + ": key 'parallel.ranks'";
}

void read_angles(const toml::table& root, const DeckContext& file, Scene& s) {
  TableReader r(subtable(root, "angles", file), "angles.", file);
  r.allow_only({"n_mu", "n_phi", "polar_axis"});
  s.n_mu = static_cast<int>(r.integer("n_mu", s.n_mu, 2, 512));
  s.n_phi = static_cast<int>(r.integer("n_phi", s.n_phi, 2, 1024));
  if (s.n_mu % 2) r.fail(r.get("n_mu"), "n_mu", "must be even (symmetric quadrature)");
  if (s.n_phi % 2) r.fail(r.get("n_phi"), "n_phi", "must be even (reflection partners)");
  s.polar_axis = r.choice("polar_axis", "z", {"z", "x"}) == "x" ? quadrature::PolarAxis::x
                                                                : quadrature::PolarAxis::z;
}

void read_frequency(const toml::table& root, const DeckContext& file, Scene& s) {
  TableReader r(subtable(root, "frequency", file), "frequency.", file);
  r.allow_only({"edges", "min", "max", "bins", "spacing", "redistribution"});
  if (r.has("edges")) {
    for (const char* k : {"min", "max", "bins", "spacing"})
      if (r.has(k)) r.fail(r.get(k), k, "give either frequency.edges or min/max/bins, not both");
    s.frequency_edges = r.numbers("edges");
    const auto& e = s.frequency_edges;
    if (e.size() < 2) r.fail(r.get("edges"), "edges", "needs at least two edges");
    for (std::size_t i = 0; i < e.size(); ++i)
      if (!(e[i] > 0.0) || (i && !(e[i] > e[i - 1])))
        r.fail(r.get("edges"), "edges", "must be positive and strictly increasing");
  } else if (r.has("min") || r.has("max") || r.has("bins")) {
    const double lo = r.positive("min", 1.0), hi = r.positive("max", 1.0);
    if (!(hi > lo)) r.fail(r.get("max"), "max", "must exceed frequency.min");
    const auto bins = r.integer("bins", 1, 1, 100000);
    const bool log = r.choice("spacing", "linear", {"linear", "log"}) == "log";
    s.frequency_edges.clear();
    for (long long i = 0; i <= bins; ++i) {
      const double t = static_cast<double>(i) / static_cast<double>(bins);
      s.frequency_edges.push_back(log ? lo * std::pow(hi / lo, t) : lo + (hi - lo) * t);
    }
  }
  if (const toml::node* n = r.get("redistribution")) {
    const std::size_t bins = s.frequency_edges.size() - 1;
    auto rows = n->as_array();
    if (!rows || rows->size() != bins)
      r.fail(*n, "redistribution",
             "expected " + std::to_string(bins) + " rows (one per bin) of " + std::to_string(bins) +
                 " numbers");
    for (const auto& row : *rows) {
      const auto values = r.numbers(row, "redistribution");
      if (values.size() != bins)
        r.fail(row, "redistribution", "each row needs " + std::to_string(bins) + " numbers");
      double sum = 0.0;
      for (double v : values) {
        if (!(v >= 0.0)) r.fail(row, "redistribution", "probabilities must be >= 0");
        sum += v;
      }
      if (std::abs(sum - 1.0) > 1e-12)
        r.fail(row, "redistribution",
               "each row must sum to 1 (photons are conserved); this one sums to " +
                   std::to_string(sum));
      s.redistribution.insert(s.redistribution.end(), values.begin(), values.end());
    }
  }
}

ShapeSpec read_shape(const TableReader& r, int dimension) {
  ShapeSpec sh;
  const std::string kind =
      r.choice("shape", "everywhere", {"everywhere", "box", "sphere", "cylinder"});
  auto forbid = [&](std::initializer_list<const char*> keys) {
    for (const char* k : keys)
      if (r.has(k)) r.fail(r.get(k), k, "not used by shape \"" + kind + "\"");
  };
  if (kind == "everywhere") {
    forbid({"lower", "upper", "center", "radius", "axis"});
  } else if (kind == "box") {
    forbid({"center", "radius", "axis"});
    sh.kind = ShapeKind::box;
    sh.lower = r.point("lower", dimension);
    sh.upper = r.point("upper", dimension);
  } else {
    forbid({"lower", "upper"});
    sh.kind = kind == "sphere" ? ShapeKind::sphere : ShapeKind::cylinder;
    sh.center = r.point("center", dimension);
    sh.radius = r.positive("radius", 0.0);
    if (sh.kind == ShapeKind::cylinder) {
      const std::string ax = r.choice("axis", "z", {"x", "y", "z"});
      sh.axis = ax[0] - 'x';
    } else {
      forbid({"axis"});
    }
  }
  return sh;
}

void read_regions(const toml::table& root, const DeckContext& file, Scene& s) {
  const toml::node* n = root.get("region");
  if (!n) return;
  auto arr = n->as_array();
  if (!arr)
    throw DeckError(file.where(n->source(), "region") +
                    ": key 'region': expected [[region]] tables");
  int index = 0;
  for (const auto& el : *arr) {
    ++index;
    auto t = el.as_table();
    if (!t)
      throw DeckError(file.where(el.source(), "region") +
                      ": key 'region': expected [[region]] tables");
    TableReader r(*t, "region.", file);
    r.allow_only({"shape", "lower", "upper", "center", "radius", "axis", "sigma_a", "sigma_s",
                  "phase", "source", "temperature", "eta"});
    RegionSpec reg;
    reg.origin = "region " + std::to_string(index);
    reg.origin_line = file.where(t->source(), "region");
    reg.shape = read_shape(r, s.dimension);
    // Transient problems may make any field depend on t.
    const std::vector<std::string> time =
        s.time.transient ? std::vector<std::string>{"t"} : std::vector<std::string>{};
    std::vector<std::string> source_vars = kDirection;
    source_vars.insert(source_vars.end(), time.begin(), time.end());
    // Direction-dependent absorption (anisotropic media); scattering stays isotropic in it.
    if (r.has("sigma_a")) reg.sigma_a = field(r, "sigma_a", reg.origin, source_vars);
    if (r.has("sigma_s")) reg.sigma_s = field(r, "sigma_s", reg.origin, source_vars);
    if (r.has("source")) reg.source = field(r, "source", reg.origin, source_vars);
    if (r.has("temperature")) {
      reg.temperature = field(r, "temperature", reg.origin, time);
      // A temperature belongs to the matter, not to a frequency: B_nu(T) supplies the nu.
      if (reg.temperature->frequency_dependent)
        r.fail(r.get("temperature"), "temperature",
               "may not depend on nu: a temperature belongs to the matter, and B_nu(T) over each "
               "bin supplies "
               "the frequency dependence");
    }
    if (r.has("eta")) {
      // A time-dependent index (frequency shift) only in transient problems.
      reg.eta = field(r, "eta", reg.origin, time);
      if (!reg.eta->is_expression() && !reg.eta->sampled && !(reg.eta->constant > 0.0))
        r.fail(r.get("eta"), "eta", "must be > 0");
    }
    if (const toml::node* ph = r.get("phase")) {
      if (auto str = ph->as_string()) {
        if (str->get() != "isotropic")
          r.fail(*ph, "phase", "expected \"isotropic\" or { henyey_greenstein = g }");
        reg.henyey_greenstein_g = 0.0;
      } else if (auto pt = ph->as_table()) {
        TableReader pr(*pt, "region.phase.", file);
        pr.allow_only({"henyey_greenstein"});
        if (!pr.has("henyey_greenstein"))
          r.fail(*ph, "phase", "expected { henyey_greenstein = g }");
        const double g = pr.number(*pr.get("henyey_greenstein"), "henyey_greenstein");
        if (!(g > -1.0 && g < 1.0))
          pr.fail(*pr.get("henyey_greenstein"), "henyey_greenstein", "g must lie in (-1, 1)");
        reg.henyey_greenstein_g = g;
      } else {
        r.fail(*ph, "phase", "expected \"isotropic\" or { henyey_greenstein = g }");
      }
    }
    s.regions.push_back(std::move(reg));
  }
}

void read_boundary(const toml::table& root, const DeckContext& file, Scene& s) {
  TableReader r(subtable(root, "boundary", file), "boundary.", file);
  r.allow_only({"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"});
  for (int f = 0; f < 6; ++f) {
    const std::string key = kFaceNames[f];
    const toml::node* n = r.get(key);
    if (!n) continue;
    if (f / 2 >= s.dimension)
      r.fail(*n, key,
             "the grid is " + std::to_string(s.dimension) + "D: it has no " + key + " face");
    BoundarySpec& b = s.boundaries[f];
    const std::string expected =
        "expected \"vacuum\", \"reflective\", \"periodic\", { isotropic = L }, { temperature = T } "
        "or { beam = { direction = [...], flux = F } }";
    if (auto str = n->as_string()) {
      const std::string v = str->get();
      if (v == "vacuum")
        b.kind = FaceKind::vacuum;
      else if (v == "reflective")
        b.kind = FaceKind::reflective;
      else if (v == "periodic")
        b.kind = FaceKind::periodic;
      else
        r.fail(*n, key, "\"" + v + "\": " + expected);
    } else if (auto t = n->as_table()) {
      TableReader br(*t, "boundary." + key + ".", file);
      br.allow_only({"isotropic", "beam", "temperature"});
      if (static_cast<int>(br.has("isotropic")) + br.has("beam") + br.has("temperature") != 1)
        r.fail(*n, key, expected);
      if (br.has("temperature")) {
        b.kind = FaceKind::isotropic;
        b.temperature = br.number(*br.get("temperature"), "temperature");
        if (!(*b.temperature >= 0.0))
          br.fail(*br.get("temperature"), "temperature", "must be >= 0");
      } else if (br.has("isotropic")) {
        b.kind = FaceKind::isotropic;
        b.radiance = br.number(*br.get("isotropic"), "isotropic");
        if (!(b.radiance >= 0.0))
          br.fail(*br.get("isotropic"), "isotropic", "radiance must be >= 0");
      } else {
        auto bt = br.get("beam")->as_table();
        if (!bt) br.fail(*br.get("beam"), "beam", "expected { direction = [...], flux = F }");
        TableReader beam(*bt, "boundary." + key + ".beam.", file);
        beam.allow_only({"direction", "flux", "lower", "upper"});
        if (beam.has("lower") != beam.has("upper"))
          beam.fail_table("give both 'lower' and 'upper' of the lit window, or neither");
        if (beam.has("lower"))
          b.window =
              std::make_pair(beam.point("lower", s.dimension), beam.point("upper", s.dimension));
        b.kind = FaceKind::beam;
        b.normal_flux = beam.number("flux", 0.0);
        if (!(b.normal_flux >= 0.0)) beam.fail(*beam.get("flux"), "flux", "must be >= 0");
        const auto d = beam.numbers("direction");
        if (d.size() != 3)
          beam.fail(*beam.get("direction"), "direction", "expected three components");
        glm::dvec3 dir(d[0], d[1], d[2]);
        const double len = std::sqrt(dir.x * dir.x + dir.y * dir.y + dir.z * dir.z);
        if (!(len > 0.0)) beam.fail(*beam.get("direction"), "direction", "must be non-zero");
        dir /= len;
        const double inward = (f % 2 == 0 ? 1.0 : -1.0) * dir[f / 2];
        if (!(inward > 0.0))
          beam.fail(*beam.get("direction"), "direction",
                    "must point into the domain through " + key);
        b.direction = dir;
      }
    } else {
      r.fail(*n, key, expected);
    }
  }
  for (int axis = 0; axis < s.dimension; ++axis) {
    const bool lo = s.boundaries[2 * axis].kind == FaceKind::periodic,
               hi = s.boundaries[2 * axis + 1].kind == FaceKind::periodic;
    if (lo != hi) {
      const std::string key = kFaceNames[lo ? 2 * axis : 2 * axis + 1];
      r.fail(r.get(key), key,
             "periodic faces come in pairs: set both " + std::string(kFaceNames[2 * axis]) +
                 " and " + kFaceNames[2 * axis + 1]);
    }
  }
}

void read_time(const toml::table& root, const DeckContext& file, Scene& s) {
  if (!root.contains("time")) {
    if (s.time.transient)
      throw DeckError(file.path + ":1: problem.mode = \"transient\" needs a [time] table");
    return;
  }
  TableReader r(subtable(root, "time", file), "time.", file);
  if (!s.time.transient)
    r.fail_table("only transient problems have a [time] table (set problem.mode = \"transient\")");
  r.allow_only({"start", "end", "step", "cfl", "scheme", "initial", "output_every"});
  s.time.start = r.number("start", 0.0);
  if (!r.has("end")) r.fail_table("missing key 'end'");
  s.time.end = r.number(*r.get("end"), "end");
  if (!(s.time.end > s.time.start)) r.fail(r.get("end"), "end", "must exceed time.start");
  if (r.has("step") == r.has("cfl")) r.fail_table("give exactly one of 'step' and 'cfl'");
  if (r.has("step")) {
    s.time.step = r.positive("step", 0.0);
    const double steps = (s.time.end - s.time.start) / s.time.step;
    if (!(steps <= kMaxTimeSteps))
      r.fail(r.get("step"), "step",
             "gives " + std::to_string(steps) +
                 " steps over [start, end], more than the limit of " +
                 std::to_string(static_cast<long long>(kMaxTimeSteps)));
  }
  if (r.has("cfl")) s.time.cfl = r.positive("cfl", 0.0);
  s.time.scheme = r.choice("scheme", "backward_euler", {"backward_euler", "bdf2"}) == "bdf2"
                      ? TimeScheme::bdf2
                      : TimeScheme::backward_euler;
  s.time.output_every = static_cast<int>(r.integer("output_every", 1, 1, 1000000000));
  if (const toml::node* n = r.get("initial")) {
    if (auto str = n->as_string(); str && str->get() == "vacuum") {
      s.time.initial.reset();
    } else {
      FieldSpec f = field(r, "initial", "time", kDirection);
      if (!f.is_expression() && f.constant < 0.0) r.fail(*n, "initial", "radiance must be >= 0");
      s.time.initial = f;
    }
  }
}

void read_solver(const toml::table& root, const DeckContext& file, Scene& s) {
  TableReader r(subtable(root, "solver", file), "solver.", file);
  r.allow_only({"scheme", "angular_scheme", "tolerance", "max_iterations", "scattering_order",
                "acceleration", "krylov_restart", "first_collision", "first_collision_tolerance",
                "error_estimate", "petsc_options"});
  s.scheme = r.choice("scheme", "step", {"step", "diamond"}) == "diamond" ? SpatialScheme::diamond
                                                                          : SpatialScheme::step;
  s.angular_scheme =
      r.choice("angular_scheme", "second_order", {"second_order", "upwind"}) == "upwind"
          ? AngularScheme::upwind
          : AngularScheme::second_order;
  s.tolerance = r.positive("tolerance", s.tolerance);
  s.max_iterations = static_cast<int>(r.integer("max_iterations", s.max_iterations, 1, 100000000));
  s.scattering_order = static_cast<int>(r.integer("scattering_order", s.scattering_order, 1, 32));
  s.scattering_order_given = r.has("scattering_order");
  const std::string acc = r.choice("acceleration", "auto", {"auto", "none", "dsa", "gmres"});
  s.acceleration = acc == "none"    ? Acceleration::none
                   : acc == "dsa"   ? Acceleration::dsa
                   : acc == "gmres" ? Acceleration::gmres
                                    : Acceleration::automatic;
  s.krylov_restart = static_cast<int>(r.integer("krylov_restart", s.krylov_restart, 2, 500));
  const std::string fc = r.choice("first_collision", "auto", {"auto", "on", "off"});
  s.first_collision = fc == "on"    ? FirstCollisionMode::on
                      : fc == "off" ? FirstCollisionMode::off
                                    : FirstCollisionMode::automatic;
  s.first_collision_tolerance =
      r.positive("first_collision_tolerance", s.first_collision_tolerance);
  if (s.first_collision_tolerance > 0.5)
    r.fail(*r.get("first_collision_tolerance"), "first_collision_tolerance",
           "must be at most 0.5 (a relative error)");
  s.error_estimate = r.choice("error_estimate", "off", {"off", "companions"}) == "companions";
  s.petsc_options = r.string("petsc_options", "");
  // PETSc takes "-name [value] -name ...": a first word without its dash would be
  // ignored without a word, so it is refused here.
  if (const auto first = s.petsc_options.find_first_not_of(" \t");
      first != std::string::npos && s.petsc_options[first] != '-')
    r.fail(*r.get("petsc_options"), "petsc_options",
           "must be PETSc options, each starting with '-' (e.g. \"-transport_ksp_monitor "
           "-diffusion_pc_type gamg\")");
  if (r.has("first_collision"))
    s.first_collision_where =
        file.where(r.get("first_collision")->source(), "solver.first_collision") +
        ": key 'solver.first_collision'";
}

void read_output(const toml::table& root, const DeckContext& file, Scene& s) {
  TableReader r(subtable(root, "output", file), "output.", file);
  r.allow_only({"vtk", "per_bin", "probes", "probe_references", "average", "reference_tolerance",
                "line", "checkpoint_every", "target", "pieces"});
  s.time.checkpoint_every = static_cast<int>(r.integer("checkpoint_every", 0, 0, 1000000000));
  if (s.time.checkpoint_every > 0 && !s.time.transient)
    r.fail(r.get("checkpoint_every"), "checkpoint_every",
           "checkpoints are for transient runs (problem.mode = \"transient\")");
  // Points where the solution is sampled must lie in the domain (interpolation would
  // otherwise clamp them silently to the nearest boundary value).
  auto inside = [&s](const TableReader& t, const toml::node& n, const std::string& key,
                     const glm::dvec3& p) {
    for (int a = 0; a < s.dimension; ++a)
      if (!(p[a] >= s.lower[static_cast<std::size_t>(a)] &&
            p[a] <= s.upper[static_cast<std::size_t>(a)]))
        t.fail(n, key,
               "point outside the grid (axis " + std::to_string(a) + ": " + std::to_string(p[a]) +
                   " not in [" + std::to_string(s.lower[static_cast<std::size_t>(a)]) + ", " +
                   std::to_string(s.upper[static_cast<std::size_t>(a)]) + "])");
    return p;
  };
  s.reference_tolerance = r.positive("reference_tolerance", s.reference_tolerance);
  s.write_vtk = r.boolean("vtk", s.write_vtk);
  const std::string pieces = r.choice("pieces", "auto", {"auto", "gathered", "per_rank"});
  s.pieces = pieces == "gathered"   ? OutputPieces::gathered
             : pieces == "per_rank" ? OutputPieces::per_rank
                                    : OutputPieces::automatic;
  s.per_bin_moments = r.boolean("per_bin", s.per_bin_moments);
  if (const toml::node* n = r.get("probes")) {
    auto arr = n->as_array();
    if (!arr) r.fail(*n, "probes", "expected an array of points");
    for (const auto& p : *arr)
      s.probes.push_back(inside(r, p, "probes", r.point(p, "probes", s.dimension)));
  }
  if (const toml::node* n = r.get("probe_references")) {
    s.probe_references = r.numbers(*n, "probe_references");
    if (s.probe_references.size() != s.probes.size())
      r.fail(
          *n, "probe_references",
          "needs one value per entry of output.probes (" + std::to_string(s.probes.size()) + ")");
  }
  // [[output.KEY]] entries, each read by `entry` with a reader for its own keys.
  auto for_each_table = [&](const std::string& key, const auto& entry) {
    const toml::node* n = r.get(key);
    if (!n) return;
    auto arr = n->as_array();
    if (!arr) r.fail(*n, key, "expected [[output." + key + "]] tables");
    for (const auto& el : *arr) {
      auto t = el.as_table();
      if (!t) r.fail(el, key, "expected [[output." + key + "]] tables");
      entry(TableReader(*t, "output." + key + ".", file));
    }
  };
  for_each_table("average", [&](const TableReader& a) {
    a.allow_only({"name", "lower", "upper", "reference"});
    AverageSpec spec{a.string("name", "average_" + std::to_string(s.averages.size())),
                     a.point("lower", s.dimension), a.point("upper", s.dimension), std::nullopt};
    if (a.has("reference")) spec.reference = a.number(*a.get("reference"), "reference");
    s.averages.push_back(spec);
  });
  if (const toml::node* n = r.get("target")) {  // after the probes and averages it names
    auto arr = n->as_array();
    if (!arr || arr->empty()) r.fail(*n, "target", "expected a non-empty array of output names");
    for (const auto& el : *arr) {
      const auto name = el.value<std::string>();
      if (!name)
        r.fail(el, "target",
               "expected a string such as \"probe 1\", \"average NAME\", \"absorption\" or "
               "\"outflow xmax\"");
      bool known = *name == "absorption";
      for (std::size_t i = 1; i <= s.probes.size(); ++i)
        known = known || *name == "probe " + std::to_string(i);
      for (const AverageSpec& a : s.averages) known = known || *name == "average " + a.name;
      for (int f = 0; f < 2 * s.dimension; ++f)
        known = known || *name == std::string("outflow ") + kFaceNames[static_cast<std::size_t>(f)];
      if (!known)
        r.fail(
            el, "target",
            "'" + *name + "' names no output of this deck: \"probe N\" (1 to " +
                std::to_string(s.probes.size()) +
                "), \"average NAME\" of an [[output.average]], \"absorption\" or \"outflow FACE\"");
      s.targets.push_back(*name);
    }
  }
  for_each_table("line", [&](const TableReader& l) {
    l.allow_only({"name", "from", "to", "points", "per_bin"});
    LineSpec line;
    line.name = l.string("name", "line" + std::to_string(s.lines.size() + 1));
    const bool plain = !line.name.empty() && line.name.size() <= 64 &&
                       std::all_of(line.name.begin(), line.name.end(), [](char c) {
                         return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
                       });
    if (!plain)
      l.fail(l.get("name"), "name",
             "must be 1 to 64 letters, digits, '_' or '-' (it names the CSV file)");
    for (const LineSpec& other : s.lines)
      if (other.name == line.name)
        l.fail(l.get("name"), "name", "another [[output.line]] is named \"" + line.name + "\"");
    const glm::dvec3 from = l.point("from", s.dimension), to = l.point("to", s.dimension);
    line.from = inside(l, *l.get("from"), "from", from);
    line.to = inside(l, *l.get("to"), "to", to);
    line.points = static_cast<int>(l.integer("points", line.points, 2, 1000000));
    line.per_bin = l.boolean("per_bin", s.per_bin_moments);
    s.lines.push_back(line);
  });
}

void apply_override(toml::table& root, const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw DeckError("--set " + text + ": expected key.path=value");
  const std::string path = text.substr(0, eq);
  std::vector<std::string> keys;
  std::stringstream ss(path);
  for (std::string k; std::getline(ss, k, '.');) keys.push_back(k);
  toml::table parsed;
  const std::string value = text.substr(eq + 1);
  try {
    parsed = toml::parse("value = " + value, "--set " + text);
  } catch (const toml::parse_error& e) {
    // A bare word (scheme=diamond) is taken as a string; anything else is an error.
    const bool bare = !value.empty() && value.find_first_of("\"'[]{}=,#") == std::string::npos;
    if (!bare)
      throw DeckError("--set " + text +
                      ": value is not valid TOML: " + std::string(e.description()));
    parsed.insert("value", value);
  }
  // An array of tables takes a 1-based index, as messages number them ("region 2"):
  // region.2.sigma_a is the second [[region]]'s sigma_a.
  toml::table* t = &root;
  for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
    toml::node* n = t->get(keys[i]);
    if (!n) {
      t->insert(keys[i], toml::table{});
      n = t->get(keys[i]);
    }
    if (toml::array* a = n->as_array()) {
      const std::string& index = keys[i + 1];
      const bool number =
          !index.empty() && index.size() < 10 &&
          std::all_of(index.begin(), index.end(), [](char c) { return c >= '0' && c <= '9'; });
      const std::size_t k = number ? std::stoul(index) : 0;
      if (!number || k < 1 || k > a->size() || !(*a)[k - 1].is_table() || i + 2 >= keys.size())
        throw DeckError("--set " + text + ": '" + keys[i] + "' is a list of " +
                        std::to_string(a->size()) + " tables: name one by its number, 1 to " +
                        std::to_string(a->size()) + ", and a key in it (" + keys[i] + ".1.KEY)");
      n = &(*a)[k - 1];
      ++i;
    }
    t = n->as_table();
    if (!t) throw DeckError("--set " + text + ": '" + keys[i] + "' is not a table");
  }
  t->insert_or_assign(keys.back(), *parsed.get("value"));
}

/// Validates a parsed deck into a Scene; `path` names it in messages.
Scene scene_of(toml::table root, const std::string& path,
               const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) apply_override(root, o);
  const DeckContext context{path, overrides};
  TableReader top(root, "", context);
  top.allow_only({"problem", "grid", "angles", "frequency", "region", "boundary", "time", "solver",
                  "output", "effects", "parallel"});
  Scene s;
  s.deck_path = path;
  read_problem(root, context, s);
  read_grid(root, context, s);
  read_parallel(root, context, s);
  read_angles(root, context, s);
  read_frequency(root, context, s);
  read_regions(root, context, s);
  read_boundary(root, context, s);
  read_time(root, context, s);
  {
    TableReader r(subtable(root, "effects", context), "effects.", context);
    r.allow_only({"refraction"});
    s.refraction_forced_off = r.choice("refraction", "auto", {"auto", "off"}) == "off";
  }
  read_solver(root, context, s);
  read_output(root, context, s);
  // SI temperatures emit where k T / h lies, 10^12 to 10^15 Hz for furnaces to stars: the
  // natural-units default bin (0.5 to 1.5) would hold none of it, so SI decks with a
  // temperature must say which frequencies they resolve.
  if (s.units == Units::si && !root.contains("frequency")) {
    double hottest = 0.0;
    std::string where;
    for (const RegionSpec& reg : s.regions)
      if (reg.temperature) {
        if (where.empty()) where = reg.origin_line + ": key 'region.temperature'";
        if (!reg.temperature->is_expression() && !reg.temperature->sampled)
          hottest = std::max(hottest, reg.temperature->constant);
      }
    for (int f = 0; f < 6; ++f)
      if (s.boundaries[static_cast<std::size_t>(f)].temperature) {
        const std::string key = std::string("boundary.") + kFaceNames[static_cast<std::size_t>(f)];
        const toml::node* face = root.at_path(key).node();
        if (where.empty())
          where = (face ? context.where(face->source(), key) : path) + ": key '" + key + "'";
        hottest = std::max(hottest, *s.boundaries[static_cast<std::size_t>(f)].temperature);
      }
    if (!where.empty()) {
      char hint[256] = "";
      if (hottest > 0.0) {
        const double kt_h = 1.380649e-23 * hottest / 6.62607015e-34;  // Hz
        std::snprintf(hint, sizeof hint,
                      " (for T = %g K, say min = %.2g, max = %.2g, bins = 16, spacing = \"log\": "
                      "0.05 to 20 k T / h, "
                      "which holds all but ~1e-5 of the emission)",
                      hottest, 0.05 * kt_h, 20.0 * kt_h);
      }
      throw DeckError(
          where +
          ": problem.units = \"si\" with a temperature needs a [frequency] table: the default "
          "bin 0.5 to 1.5 Hz holds essentially none of a black body's emission" +
          std::string(hint));
    }
  }
  const bool directional_scattering =
      std::any_of(s.regions.begin(), s.regions.end(),
                  [](const RegionSpec& reg) { return reg.sigma_s && reg.sigma_s->directional; });
  for (const RegionSpec& reg : s.regions)
    if (directional_scattering &&
        ((reg.henyey_greenstein_g && *reg.henyey_greenstein_g != 0.0) || !s.redistribution.empty()))
      throw DeckError(
          reg.origin_line +
          ": key 'region.sigma_s': a direction-dependent sigma_s is available with an "
          "isotropic, elastic phase only (no Henyey-Greenstein, no frequency.redistribution)");
  if (!s.redistribution.empty())
    for (const RegionSpec& reg : s.regions)
      if (reg.henyey_greenstein_g && *reg.henyey_greenstein_g != 0.0)
        throw DeckError(reg.origin_line +
                        ": key 'region.phase': inelastic redistribution (frequency.redistribution) "
                        "with a Henyey-Greenstein phase is not available in this version");
  return s;
}

}  // namespace

Scene read_deck(const std::string& path, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw DeckError(path + ":" + std::to_string(e.source().begin.line) + ": " +
                    std::string(e.description()));
  }
  return scene_of(std::move(root), path, overrides);
}

Scene read_deck_text(std::string_view text, const std::string& path,
                     const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw DeckError(path + ":" + std::to_string(e.source().begin.line) + ": " +
                    std::string(e.description()));
  }
  return scene_of(std::move(root), path, overrides);
}

}  // namespace ordinate::io
