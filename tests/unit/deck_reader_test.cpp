// Deck validation: every error names the file, the line and the key.
#include "solver/io/deck_reader.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>

#include "tests/support/deck_runner.hpp"

using ordinate::io::DeckError;
using ordinate::io::read_deck;
using ordinate::testing::write_temp_deck;

namespace {

const char* kMinimal = R"([problem]
name = "t"
[grid]
cells = [10]
lower = [0.0]
upper = [1.0]
)";

std::string error_of(const std::string& toml, const std::vector<std::string>& overrides = {}) {
  const std::string path = write_temp_deck(toml);
  try {
    read_deck(path, overrides);
  } catch (const DeckError& e) {
    std::filesystem::remove(path);
    std::string msg = e.what();
    const auto pos = msg.find(path);
    if (pos != std::string::npos) msg.replace(pos, path.size(), "DECK");
    return msg;
  }
  std::filesystem::remove(path);
  return "no error";
}

TEST(DeckReader, MinimalDeckHasDocumentedDefaults) {
  const std::string path = write_temp_deck(kMinimal);
  const auto s = read_deck(path);
  EXPECT_EQ(s.dimension, 1);
  EXPECT_EQ(s.cells[0], 10u);
  ASSERT_EQ(s.frequency_edges.size(), 2u);
  EXPECT_DOUBLE_EQ(s.frequency_edges[0], 0.5);
  EXPECT_EQ(s.boundaries[0].kind, ordinate::FaceKind::vacuum);
  std::filesystem::remove(path);
}

TEST(DeckReader, UnknownKeyNamesLineAndNearestKey) {
  EXPECT_EQ(error_of(std::string(kMinimal) + "[angles]\nn_mu = 4\nn_pih = 8\n"),
            "DECK:9: key 'angles.n_pih': unknown key; did you mean 'angles.n_phi'?");
}

TEST(DeckReader, TypeErrorNamesLine) {
  EXPECT_EQ(error_of(std::string(kMinimal) + "[solver]\ntolerance = \"small\"\n"),
            "DECK:8: key 'solver.tolerance': expected a number, got string");
}

TEST(DeckReader, OutOfRangeNamesLine) {
  EXPECT_EQ(error_of(std::string(kMinimal) + "[angles]\nn_mu = 3\n"),
            "DECK:8: key 'angles.n_mu': must be even (symmetric quadrature)");
}

TEST(DeckReader, BadExpressionNamesLine) {
  const std::string msg = error_of(std::string(kMinimal) + "[[region]]\nsigma_a = \"2 * (x + \"\n");
  EXPECT_EQ(msg.rfind("DECK:8: key 'region.sigma_a': bad expression \"2 * (x + \"", 0), 0u) << msg;
}

TEST(DeckReader, DirectionIsAllowedInSourcesAndCoefficientsOnly) {
  const std::string msg =
      error_of(std::string(kMinimal) + "[[region]]\ntemperature = \"1 + ox\"\n");
  EXPECT_NE(msg.find("DECK:8: key 'region.temperature': bad expression"), std::string::npos) << msg;
  const std::string path =
      write_temp_deck(std::string(kMinimal) + "[[region]]\nsource = \"1 + 0.5 * ox\"\n");
  EXPECT_TRUE(read_deck(path).regions[0].source->directional);
  std::filesystem::remove(path);
}

TEST(DeckReader, SyntaxErrorNamesLine) {
  EXPECT_EQ(error_of(std::string(kMinimal) + "[solver\n").rfind("DECK:7: ", 0), 0u);
}

TEST(DeckReader, TransientNeedsATimeTable) {
  EXPECT_NE(
      error_of(
          "[problem]\nmode = \"transient\"\n[grid]\ncells = [4]\nlower = [0.0]\nupper = [1.0]\n")
          .find("needs a [time] table"),
      std::string::npos);
}

TEST(DeckReader, FaceOfAMissingDimensionIsAnError) {
  EXPECT_EQ(error_of(std::string(kMinimal) + "[boundary]\nymin = \"vacuum\"\n"),
            "DECK:8: key 'boundary.ymin': the grid is 1D: it has no ymin face");
}

TEST(DeckReader, OverridesReplaceKeysAndAreValidatedToo) {
  const std::string path = write_temp_deck(kMinimal);
  const auto s = read_deck(path, {"grid.cells=[40]", "solver.scheme=\"diamond\""});
  EXPECT_EQ(s.cells[0], 40u);
  EXPECT_EQ(s.scheme, ordinate::SpatialScheme::diamond);
  EXPECT_THROW(read_deck(path, {"solver.shceme=\"diamond\""}), DeckError);
  try {
    read_deck(path, {"solver.shceme=\"diamond\""});
  } catch (const DeckError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--set solver.shceme=\"diamond\": key 'solver.shceme': unknown key; did you mean "
              "'solver.scheme'?");
  }
  std::filesystem::remove(path);
}

TEST(DeckReader, OverridesReachRegionsByTheirNumber) {
  const std::string path =
      write_temp_deck(std::string(kMinimal) + "[[region]]\nsigma_a = 1.0\n" +
                      "[[region]]\nshape = \"box\"\nlower = [0.0]\nupper = [0.5]\nsigma_s = 1.0\n");
  const auto s = read_deck(path, {"region.2.sigma_s=0.25", "region.1.sigma_a=\"2 + x\""});
  ASSERT_EQ(s.regions.size(), 2u);
  EXPECT_EQ(s.regions[1].sigma_s->constant, 0.25);
  EXPECT_EQ(s.regions[0].sigma_a->expression, "2 + x");
  for (const char* bad :
       {"region.3.sigma_s=1", "region.0.sigma_s=1", "region.two.sigma_s=1", "region.1=1"}) {
    try {
      read_deck(path, {bad});
      ADD_FAILURE() << bad << " accepted";
    } catch (const DeckError& e) {
      EXPECT_NE(std::string(e.what()).find("is a list of 2 tables: name one by its number, 1 to 2"),
                std::string::npos)
          << e.what();
    }
  }
  try {
    read_deck(path, {"region.2.shape=cube"});
    ADD_FAILURE() << "shape cube accepted";
  } catch (const DeckError& e) {
    EXPECT_NE(std::string(e.what()).find("--set region.2.shape=cube"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove(path);
}

TEST(DeckReader, SiTemperaturesNeedFrequencyBins) {
  const std::string si =
      "[problem]\nunits = \"si\"\n[grid]\ncells = [4]\nlower = [0.0]\nupper = [1.0]\n";
  EXPECT_NE(error_of(si + "[[region]]\nsigma_a = 1.0\ntemperature = 1500\n")
                .find("DECK:7: key 'region.temperature': problem.units = \"si\" with a temperature "
                      "needs a [frequency] "
                      "table"),
            std::string::npos);
  const std::string wall =
      error_of(si + "[[region]]\nsigma_a = 1.0\n[boundary]\nxmin = { temperature = 1500 }\n");
  EXPECT_NE(wall.find("DECK:10: key 'boundary.xmin'"), std::string::npos) << wall;
  EXPECT_NE(wall.find("min = 1.6e+12, max = 6.3e+14"), std::string::npos) << wall;
  EXPECT_EQ(
      error_of(
          si +
          "[frequency]\nmin = 1e12\nmax = 1e15\n[[region]]\nsigma_a = 1.0\ntemperature = 1500\n"),
      "no error");
  EXPECT_EQ(error_of(si + "[[region]]\nsigma_a = 1.0\n"),
            "no error");  // grey, no temperature: one bin is fine
}

TEST(DeckReader, TemperaturesMayNotDependOnFrequency) {
  EXPECT_NE(
      error_of(std::string(kMinimal) + "[[region]]\nsigma_a = 1.0\ntemperature = \"1 + nu\"\n")
          .find("DECK:9: key 'region.temperature': may not depend on nu"),
      std::string::npos);
  EXPECT_EQ(
      error_of(std::string(kMinimal) + "[[region]]\nsigma_a = 1.0\ntemperature = \"1 + x\"\n"),
      "no error");
}

TEST(DeckReader, BeamMustEnterTheDomain) {
  EXPECT_NE(error_of(std::string(kMinimal) +
                     "[boundary]\nxmin = { beam = { direction = [-1, 0, 0], flux = 1 } }\n")
                .find("must point into the domain through xmin"),
            std::string::npos);
}

}  // namespace

TEST(DeckReader, TargetNamesOnlyOutputsOfTheDeck) {
  const std::string deck = std::string(kMinimal) + "[output]\nprobes = [[0.5]]\n";
  EXPECT_EQ(error_of(deck + "target = []\n"),
            "DECK:9: key 'output.target': expected a non-empty array of output names");
  EXPECT_EQ(error_of(deck + "target = [\"probe 2\"]\n"),
            "DECK:9: key 'output.target': 'probe 2' names no output of this deck: \"probe N\" (1 "
            "to 1), \"average NAME\" of an [[output.average]], \"absorption\" or \"outflow FACE\"");
  const std::string path = write_temp_deck(deck + "target = [\"probe 1\", \"outflow xmax\"]\n");
  const auto s = read_deck(path);
  EXPECT_EQ(s.targets, (std::vector<std::string>{"probe 1", "outflow xmax"}));
  std::filesystem::remove(path);
}

namespace {

TEST(DeckReader, CamerasAreCheckedOnTheirLines) {
  const std::string base = std::string(kMinimal) + "[[region]]\nsigma_a = 1.0\n";
  const std::string ok = "[[output.camera]]\nposition = [-1.0, 0.5, 0.0]\nlook = [1.0, 0.0, 0.0]\n";
  {
    const std::string path = write_temp_deck(base + ok + "width = 1.0\npixels = [4, 1]\n");
    const auto s = read_deck(path);
    ASSERT_EQ(s.cameras.size(), 1u);
    EXPECT_EQ(s.cameras[0].name, "camera1");
    EXPECT_FALSE(s.cameras[0].perspective);
    EXPECT_EQ(s.cameras[0].pixels[0], 4);
    std::filesystem::remove(path);
  }
  EXPECT_EQ(error_of(base + ok),
            "DECK:9: key 'output.camera.width' (not set, default used): "
            "is required (the image's extent along right)");
  EXPECT_EQ(error_of(base + ok + "width = 1.0\nup = [2.0, 0.0, 0.0]\n"),
            "DECK:13: key 'output.camera.up': up (default [0, 0, 1]) must not be parallel to look");
  EXPECT_EQ(error_of(base + ok + "projection = \"perspective\"\nfov = 190\n"),
            "DECK:13: key 'output.camera.fov': must lie in (0, 180) degrees");
  EXPECT_EQ(error_of(base + ok + "width = 1.0\npixels = [0, 4]\n"),
            "DECK:13: key 'output.camera.pixels': expected [nx, ny], whole numbers from 1 to 4096");
  EXPECT_EQ(error_of(base + ok + "width = 1.0\n" + ok + "width = 1.0\nname = \"camera1\"\n"),
            "DECK:17: key 'output.camera.name': another [[output.camera]] is named \"camera1\"");
  // What a camera cannot image yet is refused, not imaged wrongly.
  const std::string hg = error_of(
      std::string(kMinimal) + "[[region]]\nsigma_s = 1.0\nphase = { henyey_greenstein = 0.5 }\n" +
      ok + "width = 1.0\n");
  EXPECT_NE(hg.find("key 'output.camera.position': cameras take the in-scatter from G, isotropic "
                    "only"),
            std::string::npos)
      << hg;
}

}  // namespace

namespace {

TEST(DeckReader, DeckPetscOptionsAreSolverKnobsOnly) {
  // A deck may come from anyone: no files, no viewers (issue 32, item 4).
  const std::string base = std::string(kMinimal) + "[solver]\npetsc_options = ";
  for (const char* bad :
       {"\"-transport_ksp_view ascii:/tmp/overwritten\"", "\"-options_file /etc/passwd\"",
        "\"-transport_ksp_view binary\"", "\"-log_view :log.txt\"", "\"-malloc_dump\""}) {
    const std::string msg = error_of(base + bad + "\n");
    EXPECT_EQ(msg.rfind("DECK:8: key 'solver.petsc_options': ", 0), 0u) << bad << ": " << msg;
    EXPECT_NE(msg.find("give other PETSc options on the command line or in PETSC_OPTIONS"),
              std::string::npos)
        << msg;
  }
  const std::string path =
      write_temp_deck(base +
                      "\"-transport_ksp_rtol 1e-9 -diffusion_pc_type gamg -transport_ksp_monitor "
                      "-diffusion_mg_levels_ksp_max_it 2 -log_view\"\n");
  EXPECT_NO_THROW(read_deck(path));
  std::filesystem::remove(path);
}

TEST(DeckReader, GeometryThatCannotStayFiniteIsRefused) {
  // upper = 1e308 made infinite emission and a NaN imbalance (issue 32, item 11).
  const std::string head = "[problem]\nname = \"t\"\n[grid]\ncells = [10]\n";
  EXPECT_NE(error_of(head + "lower = [0.0]\nupper = [1e308]\n")
                .find("key 'grid.upper': coordinates must lie within +-1e100"),
            std::string::npos);
  EXPECT_NE(error_of(head + "lower = [-1e308]\nupper = [1.0]\n")
                .find("key 'grid.lower': coordinates must lie within +-1e100"),
            std::string::npos);
  EXPECT_NE(error_of(head + "lower = [0.0]\nupper = [1e-300]\n")
                .find("cells must be at least 1e-100 wide"),
            std::string::npos);
}

TEST(DeckReader, AverageBoxesMustHoldCellsAndNamesBeUnique) {
  // Empty or inverted boxes reported G = 0 (issue 32, item 14).
  const std::string base = std::string(kMinimal) + "[[region]]\nsigma_a = 1.0\n";
  EXPECT_NE(error_of(base + "[[output.average]]\nname = \"a\"\nlower = [0.41]\nupper = [0.44]\n")
                .find("holds no cell centre of the grid"),
            std::string::npos);
  EXPECT_NE(error_of(base + "[[output.average]]\nname = \"a\"\nlower = [0.8]\nupper = [0.2]\n")
                .find("an inverted box"),
            std::string::npos);
  // A region's box likewise: with volume fractions an empty one would cover nothing.
  EXPECT_NE(error_of(std::string(kMinimal) +
                     "[[region]]\nshape = \"box\"\nlower = [0.5]\nupper = [0.5]\nsigma_a = 1.0\n")
                .find("an empty or inverted box covers no cell"),
            std::string::npos);
  EXPECT_NE(error_of(base + "[[output.average]]\nname = \"a\"\nlower = [0.0]\nupper = [0.5]\n" +
                     "[[output.average]]\nname = \"a\"\nlower = [0.5]\nupper = [1.0]\n")
                .find("another [[output.average]] is named \"a\""),
            std::string::npos);
}

}  // namespace

namespace {

/// Reading `deck` fails with a message holding `expected`, or succeeds where it is empty.
void expect_deck_error(const std::string& deck, const std::string& expected) {
  std::string msg = "no error";
  try {
    read_deck(deck);
  } catch (const DeckError& e) {
    msg = e.what();
  }
  if (expected.empty())
    EXPECT_EQ(msg, "no error");
  else
    EXPECT_NE(msg.find(expected), std::string::npos) << msg;
}

/// An ASCII .vti beside `deck` with these ImageData attributes and cell values.
std::string write_vti(const std::string& deck, const std::string& name,
                      const std::string& attributes, const std::string& values) {
  const std::string path = (std::filesystem::path(deck).parent_path() / name).string();
  std::ofstream(path) << "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\">\n"
                      << "<ImageData WholeExtent=\"0 2 0 2 0 0\" " << attributes << ">\n"
                      << "<Piece Extent=\"0 2 0 2 0 0\"><CellData Scalars=\"eta\">\n"
                      << "<DataArray type=\"Float64\" Name=\"eta\" format=\"ascii\">" << values
                      << "</DataArray>\n</CellData></Piece>\n</ImageData>\n</VTKFile>\n";
  return path;
}

TEST(DeckReader, ImageInputsWithBadGeometryOrTooFewValuesAreRefusedBeforeVtkReadsThem) {
  // Spacing "nan" was read as 1 and a rotation ignored (issue 32, item 9); an ASCII array
  // with 2 values for a 2 x 2 extent crashed VTK's reader (item 8).
  const std::string deck = write_temp_deck(
      "[problem]\nname = \"t\"\n[grid]\ncells = [4, 4]\nlower = [0.0, 0.0]\nupper = [1.0, 1.0]\n"
      "[[region]]\nsigma_a = 1.0\neta = { vti = \"image_test.vti\" }\n");
  const std::string good = "Origin=\"0 0 0\" Spacing=\"0.5 0.5 1\"";
  struct Case {
    std::string attributes, values, expected;
  };
  for (const Case& c :
       {Case{"Origin=\"0 0 0\" Spacing=\"nan nan nan\"", "1 1 1 1",
             "Spacing must be finite and > 0"},
        Case{good + " Direction=\"0 1 0 -1 0 0 0 0 1\"", "1 1 1 1", "a rotated image"},
        Case{good, "1.5 1.5", "an ASCII data array holds 2 values where its extent needs 4"},
        Case{good, "1.5 1.5 1.5 1.5", ""}}) {
    const std::string image = write_vti(deck, "image_test.vti", c.attributes, c.values);
    expect_deck_error(deck, c.expected);
    std::filesystem::remove(image);
  }
  std::filesystem::remove(deck);
}

/// Base64 of `bytes`, as VTK's binary arrays carry them.
std::string base64(const std::string& bytes) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    std::uint32_t v = 0;
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    for (std::size_t k = 0; k < 3; ++k)
      v = (v << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? digits[(v >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

std::string reversed(std::string s) { return {s.rbegin(), s.rend()}; }

template <class T>
std::string bytes_of(std::initializer_list<T> values) {
  std::string out;
  for (T v : values) out.append(reinterpret_cast<const char*>(&v), sizeof v);
  return out;
}

TEST(DeckReader, BinaryImageArraysMustStateTheBytesTheirExtentNeeds) {
  // VTK allocates and loops by the sizes a binary array states: one edited word made a
  // tiny file claim 2^31 zlib blocks, a hang (issue 32; found by file_fuzz).
  const std::string deck = write_temp_deck(
      "[problem]\nname = \"t\"\n[grid]\ncells = [4, 4]\nlower = [0.0, 0.0]\nupper = [1.0, 1.0]\n"
      "[[region]]\nsigma_a = 1.0\neta = { vti = \"image_test.vti\" }\n");
  const std::string values = bytes_of<double>({1.5, 1.5, 1.5, 1.5});  // 2 x 2 cells
  std::string big;
  for (std::size_t i = 0; i < values.size(); i += 8) big += reversed(values.substr(i, 8));
  struct Case {
    std::string compressor, payload, expected;
  };
  for (const Case& c : {
           Case{"", base64(bytes_of<std::uint32_t>({32}) + values), ""},
           // A big-endian file states its sizes in its own byte order.
           Case{" byte_order=\"BigEndian\"", base64(reversed(bytes_of<std::uint32_t>({32})) + big),
                ""},
           Case{"", base64(bytes_of<std::uint32_t>({64}) + values),
                "states 64 bytes where its extent needs 32"},
           Case{"", base64(bytes_of<std::uint32_t>({32}) + values.substr(0, 16)),
                "ends before its 32 bytes"},
           Case{" compressor=\"vtkZLibDataCompressor\"",
                base64(bytes_of<std::uint32_t>({0x80000000u, 32768, 0})),
                "impossible compression header"},
           Case{" compressor=\"vtkZLibDataCompressor\"",
                base64(bytes_of<std::uint32_t>({1, 32768, 16, 12})) + base64("0123456789ab"),
                "holds 16 bytes where its extent needs 32"},
       }) {
    const std::string path =
        (std::filesystem::path(deck).parent_path() / "image_test.vti").string();
    std::ofstream(path) << "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\""
                        << c.compressor << ">\n"
                        << "<ImageData WholeExtent=\"0 2 0 2 0 0\" Origin=\"0 0 0\" "
                           "Spacing=\"0.5 0.5 1\">\n<Piece Extent=\"0 2 0 2 0 0\"><CellData>\n"
                        << "<DataArray type=\"Float64\" Name=\"eta\" format=\"binary\">"
                        << c.payload
                        << "</DataArray>\n</CellData></Piece>\n</ImageData>\n</VTKFile>\n";
    expect_deck_error(deck, c.expected);
    std::filesystem::remove(path);
  }
  std::filesystem::remove(deck);
}

}  // namespace
