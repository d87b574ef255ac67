#include <cmath>
#include <map>

#include "solver/io/deck_table.hpp"

// The deck's sections from [problem] to [time], each read and validated by key.

namespace ordinate::io::deck {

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
  r.allow_only({"cells", "lower", "upper", "volume_fractions"});
  s.volume_fractions = r.boolean("volume_fractions", true);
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
  // Volumes, areas, distances and the balance's terms must stay finite: coordinates within
  // +-1e100 and cells at least 1e-100 wide keep a 3D cell's volume within 1e-300 to 1e300.
  constexpr double kLargest = 1e100, kNarrowest = 1e-100;
  for (int a = 0; a < s.dimension; ++a) {
    for (const char* key : {"lower", "upper"}) {
      const double v = std::string(key) == "lower" ? lo[a] : hi[a];
      if (!(std::abs(v) <= kLargest))
        r.fail(r.get(key), key,
               "coordinates must lie within +-1e100 (got " + std::to_string(v) +
                   "), so that volumes, distances and the balance stay finite");
    }
    if (!(hi[a] > lo[a]))
      r.fail(r.get("upper"), "upper", "each component must exceed grid.lower's");
    if (!((hi[a] - lo[a]) / static_cast<double>(s.cells[static_cast<std::size_t>(a)]) >=
          kNarrowest))
      r.fail(r.get("upper"), "upper",
             "cells must be at least 1e-100 wide along each axis, so that their volumes stay "
             "finite and non-zero");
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
  r.allow_only({"n_mu", "n_phi", "polar_axis", "inflow_flux"});
  s.n_mu = static_cast<int>(r.integer("n_mu", s.n_mu, 2, 512));
  s.n_phi = static_cast<int>(r.integer("n_phi", s.n_phi, 2, 1024));
  if (s.n_mu % 2) r.fail(r.get("n_mu"), "n_mu", "must be even (symmetric quadrature)");
  if (s.n_phi % 2) r.fail(r.get("n_phi"), "n_phi", "must be even (reflection partners)");
  s.polar_axis = r.choice("polar_axis", "z", {"z", "x"}) == "x" ? quadrature::PolarAxis::x
                                                                : quadrature::PolarAxis::z;
  s.exact_inflow_flux = r.choice("inflow_flux", "exact", {"exact", "quadrature"}) == "exact";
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
    for (int a = 0; a < dimension; ++a)
      if (!(sh.upper[a] > sh.lower[a]))
        r.fail(r.get("upper"), "upper",
               "each component must exceed lower's: an empty or inverted box covers no cell");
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

/// A boundary value that varies along its face: an expression in x, y, z (and nu where
/// `spectral`, t in transients), checked for finite, non-negative values where
/// BoundaryConditions evaluates it.
FieldSpec face_field(const TableReader& r, const std::string& key, const std::string& face,
                     bool spectral, bool transient) {
  FieldSpec f = field(r, key, "boundary " + face,
                      transient ? std::vector<std::string>{"t"} : std::vector<std::string>{});
  if (f.frequency_dependent && !spectral)
    r.fail(*r.get(key), key,
           "may not depend on nu: B_nu(T) over each bin supplies the frequency dependence");
  if (f.directional)
    r.fail(*r.get(key), key, "may not depend on the direction: a wall value is isotropic");
  return f;
}

/// A grey wall's emissivity: one number in [0, 1], or one per frequency bin.
void read_emissivity(const TableReader& br, std::size_t bins, BoundarySpec& b) {
  const toml::node& n = *br.get("emissivity");
  b.emissivity =
      n.is_array() ? br.numbers(n, "emissivity") : std::vector<double>{br.number(n, "emissivity")};
  if (n.is_array() && b.emissivity.size() != bins)
    br.fail(n, "emissivity",
            "expected one number or " + std::to_string(bins) + " (one per frequency bin)");
  for (double e : b.emissivity)
    if (!(e >= 0.0 && e <= 1.0)) br.fail(n, "emissivity", "must lie in [0, 1]");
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
        "expected \"vacuum\", \"reflective\", \"periodic\", { isotropic = L }, { temperature = T "
        "[, emissivity = e] } or { beam = { direction = [...], flux = F } }";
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
      br.allow_only({"isotropic", "beam", "temperature", "emissivity"});
      if (static_cast<int>(br.has("isotropic")) + br.has("beam") + br.has("temperature") != 1)
        r.fail(*n, key, expected);
      if (br.has("emissivity") && !br.has("temperature"))
        br.fail(*br.get("emissivity"), "emissivity",
                "belongs to a wall with a temperature: { temperature = T, emissivity = e }");
      if (br.has("temperature")) {
        b.kind = FaceKind::isotropic;
        if (br.get("temperature")->is_string()) {
          b.varying = face_field(br, "temperature", key, false, s.time.transient);
          b.temperature = 0.0;
        } else {
          b.temperature = br.number(*br.get("temperature"), "temperature");
        }
        if (!(*b.temperature >= 0.0))
          br.fail(*br.get("temperature"), "temperature", "must be >= 0");
        if (br.has("emissivity")) read_emissivity(br, s.frequency_edges.size() - 1, b);
      } else if (br.has("isotropic")) {
        b.kind = FaceKind::isotropic;
        if (br.get("isotropic")->is_string())
          b.varying = face_field(br, "isotropic", key, true, s.time.transient);
        else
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
        if (beam.has("flux") && beam.get("flux")->is_string())
          b.varying = face_field(beam, "flux", key, true, s.time.transient);
        else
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

}  // namespace ordinate::io::deck
