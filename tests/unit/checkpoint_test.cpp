// What a restart must match: the fingerprint changes with the deck's image fields and the
// build, and validate_checkpoint refuses records that do not fit the run.
#include "solver/io/checkpoint.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "solver/io/build_id.hpp"

using namespace ordinate;

namespace {

Scene scene_with_image(double value) {
  Scene s;
  s.deck_path = "/nonexistent/deck.toml";  // its text is the same (empty) for both
  RegionSpec r;
  FieldSpec f;
  auto image = std::make_shared<SampledField>();
  image->values = {1.0, value, 3.0};
  f.sampled = image;
  r.sigma_a = f;
  s.regions.push_back(r);
  return s;
}

TEST(Checkpoint, FingerprintFollowsTheImageFieldsAndTheBuild) {
  const std::string a = io::run_fingerprint(scene_with_image(2.0), {}, 10, 5, 0.1, 2);
  EXPECT_EQ(a, io::run_fingerprint(scene_with_image(2.0), {}, 10, 5, 0.1, 2));
  EXPECT_NE(a, io::run_fingerprint(scene_with_image(2.5), {}, 10, 5, 0.1, 2));
  EXPECT_NE(a.find(std::string("build ") + build_commit()), std::string::npos) << a;
}

io::Checkpoint fitting(int step) {
  io::Checkpoint c;
  c.state.step = step;
  c.state.psi.assign(4, 1.0);
  c.state.psi_previous.assign(4, 1.0);
  for (int s = 1; s <= step; ++s) c.record.history.push_back({0.1 * s, 1, true, 0.0, 0.0});
  c.pvd = {{0.0, "run_0000.vti"}, {0.1 * step, "run_0001.vti"}};
  c.series = {{0.0, std::vector<double>(5, 0.0)}};
  c.last_moments.assign(20, 0.0);
  return c;
}

std::string refusal(const io::Checkpoint& c) {
  try {
    io::validate_checkpoint(c, "run", 10, 4, 20, 1, 0.0, 1.0);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "accepted";
}

TEST(Checkpoint, ValidationRefusesWhatDoesNotFitTheRun) {
  EXPECT_EQ(refusal(fitting(3)), "accepted");
  EXPECT_NE(refusal(fitting(11)).find("outside 1..10"), std::string::npos);
  io::Checkpoint c = fitting(3);
  c.record.history.pop_back();
  EXPECT_NE(refusal(c).find("holds 2 steps, not 3"), std::string::npos);
  c = fitting(3);
  c.pvd.back().second = "../../x.vti";
  EXPECT_NE(refusal(c).find("not one of this run's time levels"), std::string::npos);
  c = fitting(3);
  c.series.front().values.pop_back();
  EXPECT_NE(refusal(c).find("ragged"), std::string::npos);
  c = fitting(3);
  c.state.psi[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(refusal(c).find("not finite"), std::string::npos);
  c = fitting(3);
  c.record.history[1].time = 0.05;
  EXPECT_NE(refusal(c).find("do not advance"), std::string::npos);
}

}  // namespace
