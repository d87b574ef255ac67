// Runs that cannot give a trustworthy answer say so: a deck with a non-finite number is
// refused where it is written, a solution that stops being finite is never reported as
// converged, and a step count beyond what a run can count is refused.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include "solver/core/time_stepper.hpp"
#include "solver/io/deck_reader.hpp"
#include "tests/support/deck_runner.hpp"

using namespace ordinate;

namespace {

const std::string kSlab = R"(
[grid]
cells = [4]
lower = [0.0]
upper = [1.0]
[angles]
n_mu = 4
n_phi = 4
)";

/// The DeckError's message for a deck, or "" when it is accepted.
std::string refusal(const std::string& toml) {
  try {
    io::read_deck(ordinate::testing::write_temp_deck(toml));
  } catch (const io::DeckError& e) {
    return e.what();
  }
  return "";
}

TEST(Reliability, NonFiniteNumbersAreRefusedWhereTheyAreWritten) {
  const std::string boundary =
      refusal(kSlab + "[[region]]\nsigma_a = 1.0\n[boundary]\nxmin = { isotropic = inf }\n");
  EXPECT_NE(boundary.find("boundary.xmin.isotropic"), std::string::npos) << boundary;
  EXPECT_NE(boundary.find("finite"), std::string::npos) << boundary;
  const std::string edges =
      refusal(kSlab + "[frequency]\nedges = [1.0, inf]\n[[region]]\nsigma_a = 1.0\n");
  EXPECT_NE(edges.find("frequency.edges"), std::string::npos) << edges;
  const std::string probe =
      refusal(kSlab + "[[region]]\nsigma_a = 1.0\n[output]\nprobes = [[nan]]\n");
  EXPECT_NE(probe.find("finite"), std::string::npos) << probe;
  const std::string bound = refusal(R"(
[grid]
cells = [4]
lower = [0.0]
upper = [inf]
[[region]]
sigma_a = 1.0
)");
  EXPECT_NE(bound.find("grid.upper"), std::string::npos) << bound;
}

TEST(Reliability, ASolutionThatIsNotFiniteIsNeverConverged) {
  // Extreme but finite inputs whose radiance overflows or turns NaN: each run must stop
  // unconverged and say where the first non-finite value sits.
  for (const std::string& region : {std::string("sigma_a = 1.0\nsource = 1e308\n"),
                                    std::string("sigma_a = 1.0\ntemperature = 1e-300\n")}) {
    const auto run = ordinate::testing::run_deck_text(kSlab + "[[region]]\n" + region);
    EXPECT_FALSE(run.result.converged) << region;
    EXPECT_NE(run.result.diagnosis.find("not finite"), std::string::npos) << run.result.diagnosis;
    EXPECT_NE(run.result.diagnosis.find("cell ("), std::string::npos) << run.result.diagnosis;
    // No term keeps psi here: the ordinate comes from the diagnostic sweep.
    EXPECT_NE(run.result.diagnosis.find(", ordinate "), std::string::npos) << run.result.diagnosis;
  }
  // With scattering the first non-finite moment is found mid-iteration, and named with it.
  const auto iterated =
      ordinate::testing::run_deck_text(kSlab +
                                       "[[region]]\nsigma_a = 1.0\nsigma_s = 0.5\nsource = "
                                       "1e308\n[solver]\nacceleration = \"none\"\n");
  EXPECT_FALSE(iterated.result.converged);
  EXPECT_NE(iterated.result.diagnosis.find("after iteration 1"), std::string::npos)
      << iterated.result.diagnosis;
  EXPECT_NE(iterated.result.diagnosis.find(", ordinate "), std::string::npos)
      << iterated.result.diagnosis;
}

TEST(Reliability, ADenormalTimeStepStopsTheRunUnconverged) {
  Simulation sim(
      io::read_deck(ordinate::testing::write_temp_deck("[problem]\nmode = \"transient\"\n" + kSlab +
                                                       "[[region]]\nsigma_a = 1.0\nsource = 1.0\n"
                                                       "[time]\nend = 1e-320\nstep = 1e-320\n")),
      2);
  TimeStepper stepper(sim);
  const SolveResult last = stepper.run([](const StepReport&) {});
  EXPECT_FALSE(last.converged);
  EXPECT_NE(last.diagnosis.find("not finite"), std::string::npos) << last.diagnosis;
  EXPECT_NE(last.diagnosis.find(", ordinate "), std::string::npos) << last.diagnosis;
}

TEST(Reliability, ProblemNamesMustBePlainFileNames) {
  for (const std::string& name :
       {std::string("../escape"), std::string("a/b"), std::string("x<y>"), std::string(101, 'n')}) {
    const std::string message =
        refusal("[problem]\nname = \"" + name + "\"\n" + kSlab + "[[region]]\nsigma_a = 1.0\n");
    EXPECT_NE(message.find("problem.name"), std::string::npos) << name << ": " << message;
  }
  EXPECT_EQ(
      refusal("[problem]\nname = \"furnace-2.v1_a\"\n" + kSlab + "[[region]]\nsigma_a = 1.0\n"),
      "");
}

TEST(Reliability, FieldImagesAreCheckedBeforeTheyAreRead) {
  // A 700-byte image whose header claims 10^12 points, a FIFO and a file that is no
  // image: each refused with the key, none read (before, the first aborted the program).
  const std::filesystem::path dir =
      std::filesystem::path(ordinate::testing::write_temp_deck("")).parent_path();
  const std::filesystem::path huge = dir / "huge.vti", text = dir / "text.vti",
                              fifo = dir / "fifo.vti";
  std::ofstream(huge) << R"(<?xml version="1.0"?>
<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <ImageData WholeExtent="0 9999 0 9999 0 9999" Origin="0 0 0" Spacing="1 1 1">
    <Piece Extent="0 9999 0 9999 0 9999"><PointData Scalars="eta"><DataArray type="Float64" Name="eta" format="ascii">1</DataArray></PointData></Piece>
  </ImageData>
</VTKFile>
)";
  std::ofstream(text) << "not an image\n";
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const auto& [file, why] : {std::pair{huge, "limit"}, std::pair{text, "not a VTK ImageData"},
                                  std::pair{fifo, "not a regular file"}}) {
    const std::string deck = ordinate::testing::write_temp_deck(
        kSlab + "[[region]]\nsigma_a = 1.0\neta = { vti = \"" + file.string() + "\" }\n");
    std::string message;
    try {
      io::read_deck(deck);
    } catch (const io::DeckError& e) {
      message = e.what();
    }
    EXPECT_NE(message.find("region.eta.vti"), std::string::npos) << message;
    EXPECT_NE(message.find(why), std::string::npos) << message;
  }
  std::filesystem::remove(fifo);
}

TEST(Reliability, AbsentKeysWhoseDefaultFailsACheckAreNamed) {
  // Found by tests/fuzz/deck_fuzz: a check that failed on a key's default (no max above
  // frequency.min = 2, a sphere without a radius) dereferenced the absent node and crashed.
  const std::string max = refusal(kSlab + "[[region]]\nsigma_a = 1.0\n[frequency]\nmin = 2.0\n");
  EXPECT_NE(max.find("frequency.max' (not set, default used): must exceed frequency.min"),
            std::string::npos)
      << max;
  const std::string radius =
      refusal(kSlab + "[[region]]\nsigma_a = 1.0\nshape = \"sphere\"\ncenter = [0.5]\n");
  EXPECT_NE(radius.find("region.radius' (not set, default used)"), std::string::npos) << radius;
}

TEST(Reliability, ImagesOutsideTheDecksDirectoryDoNotRevealWhichFilesExist) {
  // A deck may point anywhere, but outside its own directory a missing file, a file that
  // is not an image and a directory all give the same message: the deck cannot probe the
  // machine's files. Inside it the diagnosis stays precise.
  namespace fs = std::filesystem;
  const fs::path root =
      fs::temp_directory_path() / ("ordinate_images_" + std::to_string(::getpid()));
  fs::create_directories(root / "deck");
  std::ofstream(root / "secret.txt") << "not an image\n";
  std::ofstream(root / "deck" / "text.vti") << "not an image\n";
  const fs::path deck = root / "deck" / "deck.toml";
  auto message = [&](const std::string& image) {
    std::ofstream(deck) << kSlab + "[[region]]\nsigma_a = 1.0\neta = { vti = \"" + image + "\" }\n";
    try {
      io::read_deck(deck.string());
    } catch (const io::DeckError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  auto after_name = [](const std::string& m) { return m.substr(m.find("is outside")); };
  const std::string missing = message("../missing.vti"), text = message("../secret.txt"),
                    directory = message(".."), absolute = message((root / "secret.txt").string());
  for (const std::string& m : {missing, text, directory, absolute}) {
    EXPECT_NE(m.find("region.eta.vti"), std::string::npos) << m;
    ASSERT_NE(m.find("is outside the deck's directory"), std::string::npos) << m;
    EXPECT_EQ(m.find("no such file"), std::string::npos) << m;
  }
  EXPECT_EQ(after_name(missing), after_name(text));
  EXPECT_EQ(after_name(missing), after_name(directory));
  EXPECT_EQ(after_name(missing), after_name(absolute));
  EXPECT_NE(message("text.vti").find("not a VTK ImageData"), std::string::npos);
  EXPECT_NE(message("nothing.vti").find("no such file"), std::string::npos);
  fs::remove_all(root);
}

TEST(Reliability, FieldsThatGoNegativeLaterInTheRunAreRefusedBeforeItStarts) {
  Simulation sim(
      io::read_deck(ordinate::testing::write_temp_deck(
          "[problem]\nmode = \"transient\"\n" + kSlab +
          "[[region]]\nsigma_a = \"1 - t\"\nsource = 1.0\n[time]\nend = 2.0\nstep = 0.1\n")),
      2);
  std::string message;
  try {
    sim.check_fields_over_time(64);
  } catch (const MaterialError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("sigma_a"), std::string::npos) << message;
  EXPECT_NE(message.find("at t = 1.0"), std::string::npos) << message;
}

TEST(Reliability, StepCountsBeyondTheLimitAreRefused) {
  const std::string steps = refusal("[problem]\nmode = \"transient\"\n" + kSlab +
                                    "[[region]]\nsigma_a = 1.0\n[time]\nend = 1e10\nstep = 1\n");
  EXPECT_NE(steps.find("time.step"), std::string::npos) << steps;
  EXPECT_NE(steps.find("limit"), std::string::npos) << steps;
}

}  // namespace
