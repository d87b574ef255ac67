#include "solver/io/deck_reader.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/geometric.hpp>
#include <map>
#include <set>
#include <sstream>

#include "solver/io/deck_table.hpp"
#include "solver/terms/registry.hpp"

namespace ordinate::io {
namespace deck {

/// A deck's PETSc options are solver knobs only: a deck is data that may come from anyone,
/// and PETSc's options can read and write files (-options_file, viewers such as
/// "ascii:FILE" or "binary"). Allowed: -log_view (to the terminal) and, under the prefixes
/// transport_ and diffusion_ (optionally mg_levels_ or mg_coarse_ inside), ksp_* and pc_*
/// options whose value, if any, is a plain word or number that names no viewer. Anything
/// else belongs on the command line or in PETSC_OPTIONS, which are not restricted.
void check_petsc_options(const TableReader& r, const std::string& options) {
  static const std::set<std::string> viewers{
      "binary", "draw", "socket", "hdf5",     "vtk",         "matlab",       "saws",
      "glvis",  "ams",  "adios",  "exodusii", "mathematica", "pythonviewer", "vu"};
  std::istringstream words(options);
  std::vector<std::string> tokens;
  for (std::string w; words >> w;) tokens.push_back(w);
  const auto plain = [](const std::string& w, const char* extra) {
    return !w.empty() && std::all_of(w.begin(), w.end(), [&](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || std::strchr(extra, c) != nullptr;
    });
  };
  const auto refuse = [&](const std::string& what) {
    r.fail(*r.get("petsc_options"), "petsc_options",
           what +
               ": a deck may set only solver knobs (-transport_ or -diffusion_ followed by "
               "ksp_* or pc_*, values plain words or numbers, and -log_view); give other "
               "PETSc options on the command line or in PETSC_OPTIONS");
  };
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    const std::string& t = tokens[i];
    if (t.size() < 2 || t[0] != '-' || !plain(t.substr(1), "_"))
      refuse("'" + t + "' is not an option name");
    std::string name = t.substr(1);
    const bool has_value = i + 1 < tokens.size() && tokens[i + 1][0] != '-'
                               ? true
                               : i + 1 < tokens.size() && tokens[i + 1].size() > 1 &&
                                     (std::isdigit(static_cast<unsigned char>(tokens[i + 1][1])) ||
                                      tokens[i + 1][1] == '.');  // a negative number
    const std::string value = has_value ? tokens[i + 1] : "";
    if (has_value) ++i;
    if (name == "log_view") {
      if (has_value) refuse("-log_view with a viewer ('" + value + "')");
      continue;
    }
    bool knob = false;
    for (const char* prefix : {"transport_", "diffusion_"})
      if (name.rfind(prefix, 0) == 0) {
        std::string rest = name.substr(std::strlen(prefix));
        for (const char* level : {"mg_levels_", "mg_coarse_"})
          if (rest.rfind(level, 0) == 0) rest = rest.substr(std::strlen(level));
        knob = rest.rfind("ksp_", 0) == 0 || rest.rfind("pc_", 0) == 0;
      }
    if (!knob) refuse("-" + name + " is not a solver knob");
    if (has_value && (!plain(value, "_.+-") || viewers.count(value) > 0))
      refuse("-" + name + " " + value +
             ": the value must be a plain word or number, not a viewer "
             "or a file");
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
  check_petsc_options(r, s.petsc_options);
  if (r.has("first_collision"))
    s.first_collision_where =
        file.where(r.get("first_collision")->source(), "solver.first_collision") +
        ": key 'solver.first_collision'";
}

/// output.target: the outputs --target-error bounds, each naming a probe, an average, the
/// absorption or a face's outflow of this deck (read after the probes and averages).
void read_targets(const TableReader& r, Scene& s) {
  const toml::node* n = r.get("target");
  if (!n) return;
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

/// Whether a name can name a file: 1 to 64 letters, digits, '_' or '-'.
bool plain_name(const std::string& name) {
  return !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

/// What the backward ray integrals (cameras, the final gather) cannot take yet, as the
/// rest of a sentence whose subject is the rays; empty where the scene is within them:
/// they integrate emission, the isotropic in-scatter of the solved G and the walls of a
/// steady run, and refusing is better than imaging the rest wrongly.
std::string beyond_ray_integrals(const Scene& s) {
  if (s.time.transient)
    return "image steady runs only: a transient image needs each ray's retarded time, which "
           "is not implemented yet";
  for (const RegionSpec& reg : s.regions) {
    if (reg.henyey_greenstein_g && *reg.henyey_greenstein_g != 0.0)
      return "take the in-scatter from G, isotropic only: " + reg.origin +
             " sets henyey_greenstein_g";
    for (const auto* f : {&reg.source, &reg.sigma_a, &reg.sigma_s})
      if (*f && (*f)->directional)
        return "need fields that do not depend on the direction: " + (*f)->origin + " does";
  }
  for (int f = 0; f < 2 * s.dimension; ++f)
    if (s.boundaries[f].kind == FaceKind::isotropic && s.boundaries[f].grey())
      return std::string("see walls that only emit: the grey wall on ") + kFaceNames[f] +
             " reflects, and its reflection along rays is not implemented yet";
  return "";
}

/// One [[output.camera]]; what a camera cannot image yet is refused here, on its line.
void read_camera(const TableReader& c, const DeckContext& file, Scene& s) {
  c.allow_only({"name", "projection", "position", "look", "up", "width", "fov", "pixels"});
  CameraSpec cam;
  cam.name = c.string("name", "camera" + std::to_string(s.cameras.size() + 1));
  if (!plain_name(cam.name))
    c.fail(c.get("name"), "name",
           "must be 1 to 64 letters, digits, '_' or '-' (it names the image files)");
  for (const CameraSpec& other : s.cameras)
    if (other.name == cam.name)
      c.fail(c.get("name"), "name", "another [[output.camera]] is named \"" + cam.name + "\"");
  cam.perspective =
      c.choice("projection", "orthographic", {"orthographic", "perspective"}) == "perspective";
  if (!c.has("position")) c.fail(nullptr, "position", "is required (x, y, z of the camera)");
  if (!c.has("look")) c.fail(nullptr, "look", "is required (the direction the camera looks in)");
  cam.position = c.point("position", 3);
  cam.look = c.point("look", 3);
  if (c.has("up")) cam.up = c.point("up", 3);
  const double look_length = glm::length(cam.look);
  if (!(look_length > 0.0)) c.fail(c.get("look"), "look", "must not be zero");
  cam.look /= look_length;
  cam.up -= glm::dot(cam.up, cam.look) * cam.look;
  if (!(glm::length(cam.up) > 1e-9))
    c.fail(c.has("up") ? c.get("up") : c.get("look"), c.has("up") ? "up" : "look",
           "up (default [0, 0, 1]) must not be parallel to look");
  cam.up = glm::normalize(cam.up);
  if (cam.perspective) {
    if (c.has("width")) c.fail(c.get("width"), "width", "is for orthographic cameras; use fov");
    cam.fov = c.number("fov", cam.fov);
    if (!(cam.fov > 0.0 && cam.fov < 180.0))
      c.fail(c.get("fov"), "fov", "must lie in (0, 180) degrees");
  } else {
    if (c.has("fov")) c.fail(c.get("fov"), "fov", "is for perspective cameras; use width");
    if (!c.has("width")) c.fail(nullptr, "width", "is required (the image's extent along right)");
    cam.width = c.positive("width", cam.width);
  }
  if (const toml::node* n = c.get("pixels")) {
    const std::vector<double> px = c.numbers(*n, "pixels");
    if (px.size() != 2 || px[0] != std::floor(px[0]) || px[1] != std::floor(px[1]) || px[0] < 1 ||
        px[1] < 1 || px[0] > 4096 || px[1] > 4096)
      c.fail(*n, "pixels", "expected [nx, ny], whole numbers from 1 to 4096");
    cam.pixels = {static_cast<int>(px[0]), static_cast<int>(px[1])};
  }
  cam.origin = file.where(c.get("position")->source(), "output.camera");
  if (const std::string why = beyond_ray_integrals(s); !why.empty())
    c.fail(c.get("position"), "position", "cameras " + why);
  s.cameras.push_back(cam);
}

/// One [[output.average]]: a box that holds cell centres, under a name of its own.
void read_average(const TableReader& a, Scene& s) {
  a.allow_only({"name", "lower", "upper", "reference"});
  AverageSpec spec{a.string("name", "average_" + std::to_string(s.averages.size())),
                   a.point("lower", s.dimension), a.point("upper", s.dimension), std::nullopt};
  if (a.has("reference")) spec.reference = a.number(*a.get("reference"), "reference");
  for (const AverageSpec& other : s.averages)
    if (other.name == spec.name)
      a.fail(a.get("name"), "name", "another [[output.average]] is named \"" + spec.name + "\"");
  // The box must hold at least one cell centre: an empty or inverted one would average
  // nothing and report 0.
  std::size_t centres = 1;
  for (int ax = 0; ax < s.dimension; ++ax) {
    const auto k = static_cast<std::size_t>(ax);
    if (!(spec.upper[ax] >= spec.lower[ax]))
      a.fail(a.get("upper"), "upper", "each component must be at least lower's (an inverted box)");
    const double h = (s.upper[k] - s.lower[k]) / static_cast<double>(s.cells[k]);
    std::size_t inside = 0;
    for (std::size_t i = 0; i < s.cells[k]; ++i) {
      const double c = s.lower[k] + (static_cast<double>(i) + 0.5) * h;
      inside += c >= spec.lower[ax] && c <= spec.upper[ax] ? 1 : 0;
    }
    centres *= inside;
  }
  if (centres == 0)
    a.fail(a.get("lower"), "lower",
           "the box [lower, upper] holds no cell centre of the grid: its average would be "
           "of nothing");
  s.averages.push_back(spec);
}

/// output.probe_method; an explicit final_gather is refused where the gather cannot work.
void read_probe_method(const TableReader& r, const DeckContext& file, Scene& s) {
  const std::string method =
      r.choice("probe_method", "auto", {"interpolate", "final_gather", "auto"});
  s.probe_method = method == "final_gather" ? ProbeMethod::final_gather
                   : method == "auto"       ? ProbeMethod::automatic
                                            : ProbeMethod::interpolate;
  if (const toml::node* n = r.get("probe_method")) {
    s.probe_method_where = file.where(n->source(), "output.probe_method");
    if (const std::string why = beyond_ray_integrals(s);
        s.probe_method == ProbeMethod::final_gather && !why.empty())
      r.fail(*n, "probe_method", "final_gather's rays " + why);
  }
}

void read_output(const toml::table& root, const DeckContext& file, Scene& s) {
  TableReader r(subtable(root, "output", file), "output.", file);
  r.allow_only({"vtk", "per_bin", "probes", "probe_method", "probe_references", "average",
                "reference_tolerance", "line", "checkpoint_every", "target", "pieces", "camera",
                "wall_maps"});
  s.wall_maps = r.boolean("wall_maps", false);
  if (s.wall_maps && s.time.transient)
    r.fail(r.get("wall_maps"), "wall_maps",
           "steady runs only for now (a transient's maps per time level are not written yet)");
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
  read_probe_method(r, file, s);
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
  for_each_table("average", [&](const TableReader& a) { read_average(a, s); });
  read_targets(r, s);  // after the probes and averages it names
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
  for_each_table("camera", [&](const TableReader& c) { read_camera(c, file, s); });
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
/// The tables of registered terms (solver/terms/registry.hpp): their own keys, numbers.
void read_registered_terms(const toml::table& root, const DeckContext& file, Scene& s) {
  for (const TermRegistration& reg : registered_terms()) {
    const toml::node* n = root.get(reg.section);
    if (!n) continue;
    TableReader r(subtable(root, reg.section, file), reg.section + ".", file);
    r.allow_only(reg.keys);
    DeckTermTable table{reg.section, {}, file.where(n->source(), reg.section)};
    for (const std::string& key : reg.keys)
      if (r.has(key)) table.numbers[key] = r.number(*r.get(key), key);
    s.deck_terms.push_back(std::move(table));
  }
}

Scene scene_of(toml::table root, const std::string& path,
               const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) apply_override(root, o);
  const DeckContext context{path, overrides};
  TableReader top(root, "", context);
  std::vector<std::string> sections{"problem", "grid",     "angles",  "frequency",
                                    "region",  "boundary", "time",    "solver",
                                    "output",  "effects",  "parallel"};
  for (const TermRegistration& r : registered_terms()) sections.push_back(r.section);
  top.allow_only(sections);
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
  read_registered_terms(root, context, s);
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

}  // namespace deck

Scene read_deck(const std::string& path, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw DeckError(path + ":" + std::to_string(e.source().begin.line) + ": " +
                    std::string(e.description()));
  }
  return deck::scene_of(std::move(root), path, overrides);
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
  Scene scene = deck::scene_of(std::move(root), path, overrides);
  scene.deck_text = text;
  return scene;
}

}  // namespace ordinate::io
