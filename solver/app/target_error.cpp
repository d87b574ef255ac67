#include "solver/app/target_error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "solver/app/companions.hpp"
#include "solver/app/cost_estimate.hpp"
#include "solver/app/refinement.hpp"
#include "solver/app/run_support.hpp"
#include "solver/core/problem_size.hpp"
#include "solver/io/deck_reader.hpp"
#include "solver/io/json_writer.hpp"

namespace ordinate::app {
namespace {

/// Aim at this fraction of the target: the estimates' effectivity lies in [0.5, 2] on the
/// project's referenced decks, so a predicted error of half the target keeps the true one
/// within it.
constexpr double kSafety = 0.5;

/// One target output's error model: Q* - Q(f) = sum_a error[a] f_a^(-order[a]).
struct OutputModel {
  std::string key, name;
  double value = 0.0;
  std::vector<double> error, order;  // per axis of the Model, at the model's resolution
};

/// What a solved resolution (with its own or its pilot's estimate) says about refining it.
struct Model {
  std::vector<std::string> overrides;  // the deck read with these is this resolution
  Scene scene;
  std::vector<std::string> axes;
  std::vector<double> cost_exponent;  // time ~ prod f_a^cost_exponent[a]
  std::vector<OutputModel> outputs;   // every output with an estimate
  std::vector<std::size_t> targets;   // indices into outputs
  double seconds = 0.0;               // setup and solve of this resolution
  double tolerance = 0.0;
  std::string flagged;    // target outputs whose estimate is flagged, for messages
  MemoryDrivers drivers;  // the pilot's, so that a plan's memory is its run's estimate
};

struct Plan {
  std::vector<double> factor;          // per model axis, as rounded resolutions give it
  std::vector<std::string> overrides;  // on top of the model's
  std::string resolution;
  double predicted_error = 0.0;  // worst relative error over the targets
  std::string worst;
  double predicted_seconds = 0.0;
  std::size_t memory_bytes = 0;
  bool reachable = false;
  std::string unreachable;  // why not, naming the limit (a deck key's range, the memory)
};

std::vector<std::string> target_keys(const Scene& s) {
  if (!s.targets.empty()) return s.targets;
  std::vector<std::string> keys;
  for (std::size_t i = 0; i < s.probes.size(); ++i)
    keys.push_back("probe " + std::to_string(i + 1));
  for (const AverageSpec& a : s.averages) keys.push_back("average " + a.name);
  return keys;
}

bool slab(const Scene& s) { return s.dimension == 1 && s.polar_axis == quadrature::PolarAxis::x; }

Model make_model(const Simulation& sim, const std::vector<std::string>& overrides,
                 const ErrorEstimate& e, double seconds) {
  const Scene& scene = sim.scene();
  Model m;
  m.drivers = sim.memory_drivers();
  m.overrides = overrides;
  m.scene = scene;
  m.seconds = seconds;
  m.tolerance = scene.tolerance;
  for (const Companion& c : e.companions)
    if (std::find(m.axes.begin(), m.axes.end(), c.axis) == m.axes.end()) m.axes.push_back(c.axis);
  // Time ~ f^k along each axis: k is the unknowns' growth (d for space, 2 for angle, 1 for
  // slab angles, bins and steps) or, where the first companion's time says the work grows
  // faster (more sweeps per solve: a frequency shift coupling more bins, scattering that
  // thickens cells), the measured exponent, up to 2 more. A measured slower growth is
  // set-up and noise in a small run, not a cheaper refinement.
  for (const std::string& a : m.axes) {
    const double unknowns = a == "space"   ? scene.dimension
                            : a == "angle" ? (slab(scene) ? 1.0 : 2.0)
                                           : 1.0;
    double k = unknowns;
    for (const Companion& c : e.companions)
      if (c.axis == a && c.level == 1 && c.seconds > 0.0 && c.ratio > 1.0) {
        const double measured = std::log(seconds / c.seconds) / std::log(c.ratio);
        if (std::isfinite(measured)) k = std::clamp(measured, unknowns, unknowns + 2.0);
      }
    m.cost_exponent.push_back(k);
  }
  for (const OutputError& o : e.outputs) {
    OutputModel om{o.key, o.name, o.value, std::vector<double>(m.axes.size(), 0.0),
                   std::vector<double>(m.axes.size(), 1.0)};
    for (const AxisError& a : o.axes) {
      const auto at = static_cast<std::size_t>(std::find(m.axes.begin(), m.axes.end(), a.axis) -
                                               m.axes.begin());
      if (at < m.axes.size()) {
        // A flagged axis is extrapolated at the scheme's order: finer resolutions are the
        // likelier to be asymptotic, and the run that follows checks the prediction.
        om.error[at] = a.error;
        om.order[at] = a.flagged ? a.expected_order : a.order_used;
      }
    }
    m.outputs.push_back(om);
  }
  for (const std::string& key : target_keys(scene)) {
    std::size_t found = m.outputs.size();
    for (std::size_t i = 0; i < m.outputs.size(); ++i)
      if (m.outputs[i].key == key) found = i;
    if (found == m.outputs.size())
      throw io::DeckError(scene.deck_path + ": key 'output.target': '" + key +
                          "' has no estimate (a balance term the run leaves out as negligible)");
    m.targets.push_back(found);
    for (const OutputError& o : e.outputs)
      if (o.key == key &&
          std::any_of(o.axes.begin(), o.axes.end(), [](const AxisError& a) { return a.flagged; }))
        m.flagged += (m.flagged.empty() ? "" : ", ") + key;  // an axis not asymptotic
  }
  if (m.targets.empty())
    throw io::DeckError(
        scene.deck_path +
        ": --target-error needs outputs to bound: output.probes, [[output.average]] "
        "or output.target (\"absorption\", \"outflow xmax\", ...)");
  return m;
}

/// The resolutions an axis may take, as (actual factor, refinement): a 2^(1/4) ladder
/// from 1/16 to 64 (the model is measured down to a quarter, the second companion; below
/// that the run's check against the pilot decides whether it held); cells and bins only
/// split into or merge whole ones. Rounded resolutions give the factor
/// the model uses; coarsenings the companions would refuse are left out.
std::vector<std::pair<double, Refinement>> ladder(const Scene& s, const std::string& axis,
                                                  const std::vector<std::string>& pilot,
                                                  std::string& limit) {
  // Cells and bins split whole (or merge in pairs): every face and edge of the pilot stays,
  // so material interfaces and averaging boxes it resolved stay resolved; a grid whose
  // faces miss them is not on the asymptotic curve the companions measured.
  std::vector<double> wanted;
  if (axis == "space" || axis == "frequency")
    wanted = {1.0 / 16, 0.125, 0.25, 0.5, 1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20, 24, 32, 40, 48, 64};
  else
    for (int j = -16; j <= 24; ++j) wanted.push_back(std::pow(2.0, j / 4.0));
  const Refinement at = refine_by(s, axis, 1.0);
  std::vector<std::pair<double, Refinement>> out;
  for (double f : wanted) {
    Refinement r = refine_by(s, axis, f);
    double actual = at.spacing / r.spacing;
    if (axis == "angle" && !slab(s)) actual = std::sqrt(actual);
    if (axis == "space") {  // merged cells must tile the pilot's and leave at least two per axis
      bool fits = true;
      for (int a = 0; a < s.dimension; ++a) {
        const std::size_t n = s.cells[static_cast<std::size_t>(a)];
        const auto merge = static_cast<std::size_t>(std::llround(1.0 / f));
        fits = fits && (n < 2 || (f >= 1.0 ? true : n % merge == 0 && n / merge >= 2));
      }
      if (!fits) continue;
    }
    if (axis == "frequency" && f < 1.0 &&
        (s.frequency_edges.size() - 1) % static_cast<std::size_t>(std::llround(1.0 / f)) != 0)
      continue;
    if (axis == "angle" && !slab(s) && std::llround(s.n_phi * f) < 4) continue;
    if (!out.empty() && std::abs(out.back().first - actual) < 1e-12) continue;
    if (f > 1.0) {  // a refinement the deck's keys refuse ends the ladder, and is its limit
      std::vector<std::string> all = pilot;
      all.insert(all.end(), r.overrides.begin(), r.overrides.end());
      try {
        io::read_deck(s.deck_path, all);
      } catch (const io::DeckError& e) {
        const std::string what = e.what();
        const std::size_t key = what.find("key '");
        char refined[64];
        std::snprintf(refined, sizeof refined, "%s refined x%.3g: ", axis.c_str(), actual);
        limit = refined + (key == std::string::npos ? what : what.substr(key));
        break;
      }
    }
    out.push_back({actual, std::move(r)});
  }
  return out;
}

double predicted_relative(const OutputModel& o, const std::vector<double>& f) {
  double e =
      0.0;  // the axes' magnitudes add: errors that cancel at one resolution need not at another
  for (std::size_t a = 0; a < f.size(); ++a)
    e += std::abs(o.error[a]) * std::pow(f[a], -o.order[a]);
  return e / std::max(std::abs(o.value), 1e-300);
}

Plan choose(const Model& m, double target, int threads) {
  std::vector<std::vector<std::pair<double, Refinement>>> options;
  std::vector<std::string> limits;
  for (const std::string& a : m.axes) {
    std::string limit;
    options.push_back(ladder(m.scene, a, m.overrides, limit));
    if (!limit.empty()) limits.push_back(limit);
  }
  Plan best;
  double best_cost = INFINITY;
  std::vector<std::size_t> pick(m.axes.size(), 0), best_pick;
  std::vector<double> f(m.axes.size(), 1.0);
  // Every combination, pruned by cost: a few axes of at most 33 rungs.
  auto search = [&](auto&& self, std::size_t axis, double cost) -> void {
    if (cost >= best_cost) return;
    if (axis == m.axes.size()) {
      for (std::size_t t : m.targets)
        if (predicted_relative(m.outputs[t], f) > kSafety * target) return;
      best_cost = cost;
      best_pick = pick;
      return;
    }
    for (std::size_t i = 0; i < options[axis].size(); ++i) {
      pick[axis] = i;
      f[axis] = options[axis][i].first;
      self(self, axis + 1, cost * std::pow(f[axis], m.cost_exponent[axis]));
    }
  };
  search(search, 0, 1.0);
  best.reachable = !best_pick.empty();
  if (!best.reachable) {
    best.unreachable = "not reachable within 64x the resolution along each axis";
    for (std::size_t i = 0; i < limits.size(); ++i)
      best.unreachable += (i ? "; " : " nor within the deck keys' limits (") + limits[i] +
                          (i + 1 == limits.size() ? ")" : "");
  }
  if (!best.reachable)  // report the finest the ladder allows
    for (std::size_t a = 0; a < m.axes.size(); ++a) best_pick.push_back(options[a].size() - 1);
  double cost = 1.0;
  for (std::size_t a = 0; a < m.axes.size(); ++a) {
    const auto& [factor, r] = options[a][best_pick[a]];
    best.factor.push_back(factor);
    cost *= std::pow(factor, m.cost_exponent[a]);
    if (std::abs(factor - 1.0) > 1e-12)
      for (const std::string& o : r.overrides) best.overrides.push_back(o);
    char buf[64];
    std::snprintf(buf, sizeof buf, " (x%.3g)", factor);
    best.resolution += (a ? "; " : "") + r.resolution + buf;
  }
  for (std::size_t t : m.targets) {
    const double e = predicted_relative(m.outputs[t], best.factor);
    if (e >= best.predicted_error) {
      best.predicted_error = e;
      best.worst = m.outputs[t].name;
    }
  }
  best.predicted_seconds = m.seconds * cost;
  std::vector<std::string> all = m.overrides;
  for (const std::string& o : best.overrides) all.push_back(o);
  const Scene chosen = io::read_deck(m.scene.deck_path, all);
  const mesh::StructuredGrid grid(chosen.dimension, chosen.cells, chosen.lower, chosen.upper);
  best.memory_bytes =
      estimate_size(chosen, grid,
                    static_cast<std::size_t>(chosen.n_mu) * static_cast<std::size_t>(chosen.n_phi),
                    threads, m.drivers)
          .memory_bytes;
  const std::size_t available = available_memory();
  if (best.reachable && available && best.memory_bytes > available) {
    best.reachable = false;
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "not reachable within this machine's memory: the cheapest resolution predicted "
                  "to meet it needs ~%.1f MiB, %.1f MiB are available",
                  static_cast<double>(best.memory_bytes) / (1 << 20),
                  static_cast<double>(available) / (1 << 20));
    best.unreachable = buf;
  }
  return best;
}

void print_plan(const char* stage, const Plan& p, double target) {
  std::printf(
      "%s: %s: predicted worst error %.2e (%s; aimed at %.2g of the target %.2g), ~%.3g s, ~%.1f "
      "MiB\n",
      stage, p.resolution.c_str(), p.predicted_error, p.worst.c_str(), kSafety, target,
      p.predicted_seconds, static_cast<double>(p.memory_bytes) / (1 << 20));
}

/// Worst relative estimated error over the model's targets in an estimate.
std::pair<double, std::string> worst_estimated(const ErrorEstimate& e,
                                               const std::vector<std::string>& keys) {
  std::pair<double, std::string> worst{0.0, ""};
  for (const OutputError& o : e.outputs)
    if (std::find(keys.begin(), keys.end(), o.key) != keys.end()) {
      const double r = o.error() / std::max(std::abs(o.value), 1e-300);
      if (r >= worst.first) worst = {r, o.name};
    }
  return worst;
}

/// What the stages did, for the terminal and summary.json.
struct Stage {
  std::string name, resolution;
  double seconds = 0.0, companion_seconds = 0.0;
  double predicted_error = NAN, estimated_error = NAN;
  std::string estimate_from;
};

struct TargetState {
  double target = 0.0;
  std::vector<std::string> keys;
  std::vector<Stage> stages;
  bool met = false;
  std::optional<Model> refit;  // when a run's own companions were solved: the next plan's model
};

/// The run's estimate with the pilot as its companion along the diagonal: each output's
/// measured difference from the pilot against the model's prediction of it,
/// sum_a e_a (1 - f_a^(-p_a)). Their ratio k must lie in [0.5, 2] (it rescales the
/// predicted error); an output whose k does not, or that is not in the model, is flagged.
ErrorEstimate estimate_from_pilot(const Model& m, const Plan& p, double target,
                                  const Simulation& sim, const MomentFields& moments,
                                  const Balance& balance, double seconds, bool& verified) {
  ErrorEstimate e;
  e.run_seconds = seconds;
  verified = true;
  const std::vector<NamedOutput> outputs = named_outputs(sim, moments, balance);
  for (const NamedOutput& o : outputs) {
    OutputError out{o.name, o.key, o.value, {}, o.reference};
    const auto model = std::find_if(m.outputs.begin(), m.outputs.end(),
                                    [&](const OutputModel& x) { return x.key == o.key; });
    const bool is_target =
        std::find(m.targets.begin(), m.targets.end(),
                  static_cast<std::size_t>(model - m.outputs.begin())) != m.targets.end();
    if (model == m.outputs.end()) {
      e.outputs.push_back(out);
      continue;
    }
    double predicted_difference = 0.0;
    for (std::size_t a = 0; a < m.axes.size(); ++a)
      predicted_difference += model->error[a] * (1.0 - std::pow(p.factor[a], -model->order[a]));
    const double difference = o.value - model->value;
    const double noise = 10.0 * m.tolerance * std::max(std::abs(o.value), std::abs(model->value));
    double k = 1.0;
    bool ok = true;
    // Where the pilot's error and the measured difference are both a tenth of the target
    // or less, the output is far inside it whatever k says.
    const double negligible = 0.1 * target * std::abs(o.value);
    double pilot_error = 0.0;
    for (double x : model->error) pilot_error += std::abs(x);
    if (std::abs(predicted_difference) > noise)
      k = difference / predicted_difference, ok = k >= 0.5 && k <= 2.0;
    else
      ok = std::abs(difference) <= noise + std::abs(predicted_difference);
    ok = ok || (std::abs(difference) <= negligible && pilot_error <= negligible);
    if (is_target) verified = verified && ok;
    char note[160];
    std::snprintf(
        note, sizeof note,
        "the pilot's estimate at this resolution, scaled by k = %.3g (measured / predicted "
        "difference from the pilot)%s",
        k, ok ? "" : ": outside [0.5, 2], the model does not hold");
    for (std::size_t a = 0; a < m.axes.size(); ++a)
      out.axes.push_back({m.axes[a], k * model->error[a] * std::pow(p.factor[a], -model->order[a]),
                          model->order[a], NAN, model->order[a], !ok, note});
    e.outputs.push_back(out);
  }
  return e;
}

int target_failure(const char* what, const std::string& message) {
  std::fprintf(stderr, "error: %s%s\n", what, message.c_str());
  return 1;
}

/// `body`'s exit code, with the errors a run reports turned into run's exit codes: deck
/// and field errors 1, anything else 3.
template <class Body>
int with_exit_codes(const std::string& deck, Body body) {
  try {
    return body();
  } catch (const io::DeckError& e) {
    return target_failure("", e.what());
  } catch (const MaterialError& e) {
    return target_failure("", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s: %s\n", deck.c_str(), e.what());
    return 3;
  }
}

/// The pilot (the deck as given) solved with its companions, and its model.
std::optional<Model> pilot_model(const RunArguments& args, int threads, TargetState& state,
                                 int& code) {
  Scene scene = io::read_deck(args.deck, args.overrides);
  apply_order_choice(scene, threads);
  if (!args.quiet) std::printf("pilot: %s as given\n", args.deck.c_str());
  std::fflush(stdout);
  SolvedScene pilot = solve_scene(scene, threads);
  if (!pilot.result.converged) {
    std::fprintf(stderr,
                 "error: %s: the pilot did not converge (%s): no error model to plan from\n",
                 args.deck.c_str(), pilot.result.diagnosis.c_str());
    code = 2;
    return std::nullopt;
  }
  const ErrorEstimate e =
      estimate_errors(args.deck, args.overrides, *pilot.sim, pilot.moments, pilot.balance,
                      pilot.seconds, threads, !args.quiet, &pilot.result.scatter_moments);
  if (!args.quiet) print_error_estimate(e);
  Model m = make_model(*pilot.sim, args.overrides, e, pilot.seconds);
  state.keys = target_keys(scene);
  Stage s{"pilot",
          "",
          pilot.seconds,
          e.companion_seconds,
          NAN,
          worst_estimated(e, state.keys).first,
          "its companions"};
  for (const std::string& a : m.axes)
    s.resolution += (s.resolution.empty() ? "" : "; ") + refine_by(scene, a, 1.0).resolution;
  state.stages.push_back(s);
  return m;
}

}  // namespace

void print_unreachable(const RunArguments& args, const Plan& plan, const Model& model, int attempt);

int plan_to_target(const RunArguments& args) {
  return with_exit_codes(args.deck, [&] {
    const int threads = thread_count(args.threads);
    TargetState state;
    int code = 0;
    const std::optional<Model> m = pilot_model(args, threads, state, code);
    if (!m) return code;
    const Plan p = choose(*m, args.target_error, threads);
    if (p.reachable) {
      print_plan("plan", p, args.target_error);
      return 0;
    }
    print_unreachable(args, p, *m, 1);
    return 1;
  });
}

/// summary.json's "target_error" record: the target, the outputs it bounds, whether it
/// was met, and each stage's resolution, time and errors.
void write_target_record(io::JsonWriter& j, const TargetState& state) {
  j.key("target_error").begin_object().field("target", state.target);
  j.key("outputs").begin_array();
  for (const std::string& k : state.keys) j.value(k);
  j.end_array();
  j.field("met", state.met).field("safety", kSafety);
  j.key("stages").begin_array();
  for (const Stage& s : state.stages)
    j.begin_object()
        .field("stage", s.name)
        .field("resolution", s.resolution)
        .field("seconds", s.seconds)
        .field("companion_seconds", s.companion_seconds)
        .field("predicted_error", s.predicted_error)
        .field("estimated_error", s.estimated_error)
        .field("estimate_from", s.estimate_from)
        .end_object();
  j.end_array().end_object();
}

/// The plan (and why) when no resolution within 64x the last one's meets the target.
void print_unreachable(const RunArguments& args, const Plan& plan, const Model& model,
                       int attempt) {
  print_plan("plan", plan, args.target_error);
  std::fflush(stdout);
  std::fprintf(
      stderr, "error: %s: a target error of %.2g (from %s) is %s%s\n", args.deck.c_str(),
      args.target_error, attempt == 1 ? "the pilot" : "the first run", plan.unreachable.c_str(),
      model.flagged.empty() ? ""
                            : (" by its error model; the estimates of " + model.flagged +
                               " are flagged as not asymptotic: give the deck a finer resolution")
                                  .c_str());
}

int run_to_target(const RunArguments& args) {
  if (!args.restart_dir.empty())
    return target_failure(
        "",
        "--target-error chooses its own resolutions and cannot continue a checkpoint (--restart)");
  const int threads = thread_count(args.threads);
  TargetState state;
  state.target = args.target_error;
  std::optional<Model> model;
  Plan plan;
  if (const int code = with_exit_codes(args.deck, [&] {
        int pilot_code = 0;
        model = pilot_model(args, threads, state, pilot_code);
        if (model) plan = choose(*model, args.target_error, threads);
        return pilot_code;
      }))
    return code;
  for (int attempt = 1; attempt <= 2; ++attempt) {
    if (!plan.reachable) {
      print_unreachable(args, plan, *model, attempt);
      return 1;
    }
    if (!args.quiet) print_plan(attempt == 1 ? "plan" : "plan again", plan, args.target_error);
    RunArguments run = args;
    run.target_error = 0.0;
    run.estimate_error = false;
    run.overrides = model->overrides;
    // The pilot's scattering order, so that the run does not choose it again on pilots of its own.
    run.overrides.push_back("solver.scattering_order=" +
                            std::to_string(model->scene.scattering_order));
    for (const std::string& o : plan.overrides) run.overrides.push_back(o);
    const Model used = *model;
    const Plan chosen = plan;
    state.refit.reset();
    run.estimate = [&, used, chosen, run_overrides = run.overrides, attempt](
                       const Simulation& sim, const MomentFields& m, const Balance& b,
                       double seconds) {
      bool verified = false;
      ErrorEstimate e =
          estimate_from_pilot(used, chosen, args.target_error, sim, m, b, seconds, verified);
      Stage s{"run " + std::to_string(attempt),
              chosen.resolution,
              seconds,
              0.0,
              chosen.predicted_error,
              worst_estimated(e, state.keys).first,
              "the pilot as its companion"};
      state.met = verified && s.estimated_error <= args.target_error;
      if (!state.met) {  // the model did not hold or the estimate misses: the run's own companions
        if (!args.quiet)
          std::printf("%s: the estimate from the pilot %s: solving this run's companions\n",
                      s.name.c_str(),
                      verified ? "misses the target"
                               : "does not hold (pilot-to-run difference off by over 2x)");
        std::fflush(stdout);
        e = estimate_errors(args.deck, run_overrides, sim, m, b, seconds, threads, !args.quiet);
        s.companion_seconds = e.companion_seconds;
        s.estimated_error = worst_estimated(e, state.keys).first;
        s.estimate_from = "its companions";
        state.met = s.estimated_error <= args.target_error;
        state.refit = make_model(sim, run_overrides, e, seconds);
      }
      state.stages.push_back(s);
      return std::optional<ErrorEstimate>(std::move(e));
    };
    run.summary_record = [&state](io::JsonWriter& j) { write_target_record(j, state); };
    const int code = run_command(run);
    if (code != 0) return code;
    const Stage& last = state.stages.back();
    if (!args.quiet)
      std::printf("%s: worst estimated error %.2e (from %s) %s the target %.2g\n",
                  last.name.c_str(), last.estimated_error, last.estimate_from.c_str(),
                  state.met ? "meets" : "MISSES", args.target_error);
    if (state.met) return 0;
    if (attempt == 2 || !state.refit) break;
    model = *state.refit;
    if (const int failed = with_exit_codes(args.deck, [&] {
          plan = choose(*model, args.target_error, threads);
          return 0;
        }))
      return failed;
  }
  std::fprintf(
      stderr,
      "error: %s: the estimated error %.2e misses the target %.2g after one refinement (output "
      "written; summary.json target_error says how each stage went)\n",
      args.deck.c_str(), state.stages.back().estimated_error, args.target_error);
  return 2;
}

}  // namespace ordinate::app
