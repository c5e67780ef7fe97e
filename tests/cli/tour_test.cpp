// The README's tour runs as written: every command of its first shell block, in order, in a fresh
// folder holding a copy of data/ (so that stippling's default outputs land there, not in the
// source tree), with build/bbn standing for the binary under test.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "support/helpers.hpp"

namespace bbn {

namespace fs = std::filesystem;

namespace {
// The commands of the README's "A tour of the command line" block, one per entry.
std::vector<std::string> tour_commands() {
  std::istringstream in(test::read_file(test::source_path("README.md")));
  std::string line;
  bool in_tour = false, in_block = false;
  std::vector<std::string> commands;
  while (std::getline(in, line)) {
    if (line.rfind("## A tour", 0) == 0) in_tour = true;
    if (!in_tour) continue;
    if (line.rfind("```", 0) == 0) {
      if (in_block) break;
      in_block = true;
      continue;
    }
    if (in_block && line.rfind("build/bbn ", 0) == 0) commands.push_back(line);
  }
  return commands;
}
}  // namespace

TEST(Readme, TheTourRunsAsWritten) {
  const auto commands = tour_commands();
  ASSERT_GE(commands.size(), 15u);
  const std::string dir = test::temp_dir("tour");
  fs::create_directories(dir + "/data");
  for (const char* img : {"camera.png", "coffee.png", "coins.png", "tree.avi"})
    fs::copy_file(test::source_path(std::string("data/") + img), dir + "/data/" + img);
  fs::create_directories(dir + "/build");
  fs::create_symlink(BBN_CLI, dir + "/build/bbn");
  for (const auto& c : commands) {
    std::ofstream(dir + "/step.sh") << "cd " << dir << "\nexec >out.txt 2>err.txt\n" << c << "\n";
    const int status = std::system(("sh " + dir + "/step.sh").c_str());
    EXPECT_EQ(status, 0) << c << "\n" << test::read_file(dir + "/err.txt");
    EXPECT_EQ(test::read_file(dir + "/err.txt"), "") << c;
  }
  // What the tour says it makes.
  for (const char* f : {"torus.csv",
                        "torus.json",
                        "step.csv",
                        "camera.csv",
                        "coffee.csv",
                        "a.csv",
                        "data/camera.stipple.svg",
                        "data/camera.stipple.png",
                        "coffee.svg",
                        "coffee.png",
                        "plot.svg",
                        "plot.png",
                        "r.json",
                        "fit.svg",
                        "fit.png",
                        "sheet.png",
                        "compare.json",
                        "relaxed.csv",
                        "flow.svg",
                        "aniso.csv",
                        "aniso-dda.png",
                        "s.png",
                        "r.csv",
                        "r_mean.png",
                        "r_anisotropy.png",
                        "o.png",
                        "tree.stipple.avi",
                        "video.json",
                        "video.png"})
    EXPECT_TRUE(test::file_exists(dir + "/" + f)) << f;
  EXPECT_FALSE(test::file_exists(dir + "/out.svg"));  // the --dry-run wrote nothing
}

}  // namespace bbn

namespace bbn {

// Every complete bbn command in a code block of the README and docs/*.md parses and names valid
// outputs (--dry-run: nothing is read or written), so that the docs keep up with the options.
TEST(Readme, EveryDocumentedCommandParses) {
  std::vector<std::string> files = {test::source_path("README.md")};
  for (const auto& e : fs::directory_iterator(test::source_path("docs")))
    if (e.path().extension() == ".md") files.push_back(e.path().string());
  const std::regex start(
      R"(^(?:.*?\s)?((?:build/)?bbn (?:sample|stipple|analyze|compare|render)\b.*)$)");
  std::size_t checked = 0;
  for (const auto& f : files) {
    std::istringstream in(test::read_file(f));
    std::string line, cur;
    bool block = false, open = false;
    while (std::getline(in, line)) {
      if (line.rfind("```", 0) == 0) {
        block = !block;
        continue;
      }
      if (!block) continue;
      std::string l = std::regex_replace(line, std::regex(R"(^\s+|\s+$)"), "");
      std::smatch m;
      if (!open) {
        if (l.empty() || l[0] == '#' || !std::regex_match(l, m, start)) continue;
        cur = m[1];
      } else {
        cur += " " + l;
      }
      open = !cur.empty() && cur.back() == '\\';
      if (open) {
        cur.pop_back();
        continue;
      }
      std::string c = std::regex_replace(cur, std::regex(R"(\s+#.*$)"), "");
      c = c.substr(0, c.find_first_of("|;&"));
      if (c.find('$') != std::string::npos) continue;  // a shell loop's variable
      c = std::regex_replace(c, std::regex(R"(^(build/)?bbn )"), "");
      const std::string sh = "cd " + test::source_path("") + " && " + BBN_CLI + " --dry-run " + c;
      const std::string err = test::temp_dir("docs-cmd") + "/err";
      EXPECT_EQ(std::system((sh + " >/dev/null 2>" + err).c_str()), 0) << f << ": " << cur << "\n"
                                                                       << test::read_file(err);
      ++checked;
    }
  }
  EXPECT_GE(checked, 25u);
}

}  // namespace bbn
