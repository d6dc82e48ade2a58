// Figures (report/gnuplot.h) whose paths and titles hold what a shell or gnuplot would run:
// a newline followed by gnuplot's shell escape `!`, quotes, `;`, a backtick and `$(...)`. The
// figure lands at its path, the title is drawn, and no command runs (each would create a
// file named PWNED_<n> in the working directory or the figure's).

#include "report/gnuplot.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Gnuplot, HostilePathsAndTitlesRunNothing) {
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  const fs::path root = fs::path(::testing::TempDir()) / "gnuplot_hostile";
  fs::remove_all(root);
  fs::create_directories(root);
  const fs::path cwd = fs::current_path();
  fs::current_path(root);
  const std::string payloads[] = {
      "x\n!touch PWNED_1\n",         "x'\n!touch PWNED_2\n'",  "x\"; !touch PWNED_3; \"",
      "x`touch PWNED_4`",            "x$(touch PWNED_5)",      "x;touch PWNED_6",
      "x\nsystem('touch PWNED_7')\n"};
  int n = 0;
  for (const std::string& p : payloads) {
    ++n;
    const fs::path dir = root / ("d" + std::to_string(n) + p);
    fs::create_directories(dir);
    Plot plot{"title " + p, "x " + p, "y " + p, {{"series " + p, {0, 1, 2}, {1, 2, 3}}}, false};
    std::string error;
    ASSERT_TRUE(RenderPlot(plot, (dir / ("fig" + p)).string(), &error)) << error << " " << n;
    const fs::path svg = dir / ("fig" + p + ".svg");
    ASSERT_TRUE(fs::exists(svg)) << n;
    EXPECT_TRUE(fs::exists(dir / ("fig" + p + ".png"))) << n;
    EXPECT_NE(Read(svg).find("title"), std::string::npos) << n;
    // Nothing left beside it but the figure.
    size_t entries = 0;
    for (const auto& e : fs::directory_iterator(dir)) entries += e.path().extension() == ".svg" || e.path().extension() == ".png" ? 1 : 100;
    EXPECT_EQ(entries, 2u) << n;
  }
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    EXPECT_EQ(e.path().filename().string().rfind("PWNED", 0), std::string::npos) << e.path();
  }
  fs::current_path(cwd);
}

}  // namespace
}  // namespace mvemcal
