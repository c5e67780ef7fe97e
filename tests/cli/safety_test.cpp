// Issue 11's findings, end to end through the bbn binary: outputs that never destroy what they
// were not asked to write, all of a run's outputs or none, standard output, extensions.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/helpers.hpp"
#include "support/images.hpp"

namespace bbn {

namespace fs = std::filesystem;

namespace {
std::string copy_image(const std::string& dir, const std::string& name = "coins.png") {
  fs::copy_file(test::source_path("data/" + name), dir + "/" + name);
  return dir + "/" + name;
}
std::vector<std::string> listing(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}
}  // namespace

TEST(Safety, ADeviceTargetIsWrittenThroughNotReplaced) {
  const std::string dir = test::temp_dir("safe-dev");
  // A null device node of our own stands in for /dev/null (the old code replaced it with a
  // regular file, as root); a FIFO where device nodes cannot be made.
  const std::string dev = dir + "/null";
  const bool node = ::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0;
  if (!node) {
    ASSERT_EQ(::mkfifo(dev.c_str(), 0666), 0);
    ASSERT_EQ(std::system(("cat " + dev + " >/dev/null &").c_str()), 0);
  }
  const auto r = test::run_cli("sample --domain square -n 200 -o " + dev);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(node ? fs::is_character_file(dev) : fs::is_fifo(dev));
  EXPECT_EQ(listing(dir), std::vector<std::string>{"null"});
  // Both outputs of a run on the same device (users write -o /dev/null --report /dev/null). The
  // system's own /dev/null is never a test target: a regression would replace it.
  ASSERT_EQ(test::run_cli("sample --domain square -n 200 -o " + dev + " --report " + dev).exit_code,
            0);
  EXPECT_TRUE(node ? fs::is_character_file(dev) : fs::is_fifo(dev));
}

TEST(Safety, AnInputIsNeverAnOutput) {
  const std::string dir = test::temp_dir("safe-input");
  const std::string img = copy_image(dir);
  const std::string before = test::read_file(img);
  const auto r = test::run_cli("stipple " + img + " -n 500 -o " + dir + "/s.svg --png " + img);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("one of this run's inputs"), std::string::npos) << r.err;
  EXPECT_EQ(test::read_file(img), before);
  EXPECT_EQ(listing(dir), std::vector<std::string>{"coins.png"});
  // A points file relaxed onto itself, and an analysed file written over by its report.
  ASSERT_EQ(test::run_cli("sample --domain square -n 100 -o " + dir + "/p.csv").exit_code, 0);
  const std::string pts = test::read_file(dir + "/p.csv");
  EXPECT_NE(test::run_cli("sample --domain square --init " + dir + "/p.csv --relax lloyd -o " +
                          dir + "/p.csv")
                .err.find("inputs"),
            std::string::npos);
  EXPECT_NE(
      test::run_cli("analyze " + dir + "/p.csv --radial " + dir + "/p.csv").err.find("inputs"),
      std::string::npos);
  EXPECT_EQ(test::read_file(dir + "/p.csv"), pts);
}

TEST(Safety, DashIsStandardOutput) {
  const std::string dir = test::temp_dir("safe-stdout");
  const auto r = test::run_cli("sample --domain square -n 300 --seed 3 -o -");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.substr(0, 4), "x,y\n");
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 301);
  EXPECT_FALSE(test::file_exists("-"));
  // The same bytes as a file.
  ASSERT_EQ(test::run_cli("sample --domain square -n 300 --seed 3 -o " + dir + "/p.csv").exit_code,
            0);
  EXPECT_EQ(test::read_file(dir + "/p.csv"), r.out);
  // A report on standard output is JSON and nothing else.
  const auto j = test::run_cli("sample --domain square -n 300 -o " + dir + "/q.csv --report -");
  ASSERT_EQ(j.exit_code, 0) << j.err;
  EXPECT_EQ(nlohmann::json::parse(j.out)["n"], 300);
  const auto a = test::run_cli("analyze " + dir + "/p.csv --report -");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_TRUE(nlohmann::json::accept(a.out)) << a.out;
  // Stipple: the SVG on standard output, no PNG anywhere.
  const std::string img = copy_image(dir);
  const auto s = test::run_cli("stipple " + img + " -n 300 -o -");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_EQ(s.out.substr(0, 5), "<?xml");
  EXPECT_FALSE(test::file_exists(dir + "/coins.stipple.png"));
  // Two outputs cannot share it.
  EXPECT_NE(test::run_cli("sample --domain square -n 10 -o - --report -").err.find("only one"),
            std::string::npos);
}

TEST(Safety, AFailingOutputLeavesNoOtherOutput) {
  const std::string dir = test::temp_dir("safe-none");
  const std::string img = copy_image(dir);
  const std::string bad = dir + "/nodir/x";
  // Each of these wrote its first outputs before failing on the last one.
  const std::vector<std::string> commands = {
      "sample --domain square -n 200 -o " + dir + "/p.csv --report " + bad + ".json",
      "stipple " + img + " -n 300 -o " + dir + "/s.svg --points " + bad + ".csv",
      "stipple " + img + " -n 300 -o " + dir + "/s.svg --png " + dir + "/s.jpg",
      "stipple " + img + " -n 300 -o " + dir + "/s.svg --report " + bad + ".json",
      "compare " + img + " -n 300 --metrics bilateral -o " + dir + "/c.png --report " + bad +
          ".json",
  };
  for (const auto& c : commands) {
    const auto r = test::run_cli(c);
    EXPECT_NE(r.exit_code, 0) << c;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c << "\n" << r.err;
    EXPECT_EQ(listing(dir), std::vector<std::string>{"coins.png"}) << c;
  }
  ASSERT_EQ(test::run_cli("sample --domain torus -n 500 -o " + dir + "/t.csv").exit_code, 0);
  const auto a =
      test::run_cli("analyze " + dir + "/t.csv --domain torus --sigma-v inf --spectrum " + dir +
                    "/s.png --radial " + bad + ".csv");
  EXPECT_NE(a.exit_code, 0);
  EXPECT_EQ(listing(dir), (std::vector<std::string>{"coins.png", "t.csv"}));
}

TEST(Safety, StipplePngFollowsTheOutputName) {
  const std::string dir = test::temp_dir("safe-png");
  const std::string img = copy_image(dir);
  fs::create_directories(dir + "/plots");
  auto r = test::run_cli("stipple " + img + " -n 300 -o " + dir + "/plots/a.svg");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(listing(dir + "/plots"), (std::vector<std::string>{"a.png", "a.svg"}));
  EXPECT_EQ(listing(dir), (std::vector<std::string>{"coins.png", "plots"}));  // none beside it
  EXPECT_EQ(r.out, dir + "/plots/a.svg\n" + dir + "/plots/a.png\n");
  // -o names the PNG by its extension; the SVG goes beside it.
  r = test::run_cli("stipple " + img + " -n 300 -o " + dir + "/plots/b.png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::read_file(dir + "/plots/b.png").substr(1, 3), "PNG");
  EXPECT_EQ(test::read_file(dir + "/plots/b.svg").substr(0, 5), "<?xml");
  // Extensions that do not match what bbn writes there.
  for (const std::string& c :
       {"stipple " + img + " -n 10 -o " + dir + "/x.jpg",
        "sample --domain square -n 10 -o " + dir + "/out.png",
        "compare " + img + " -n 10 -o " + dir + "/sheet.svg",
        "sample --domain square -n 10 -o " + dir + "/p.csv --report " + dir + "/r.csv"}) {
    const auto e = test::run_cli(c);
    EXPECT_EQ(e.exit_code, 1) << c;
    EXPECT_NE(e.err.find("name ending in"), std::string::npos) << c << "\n" << e.err;
  }
  EXPECT_EQ(listing(dir + "/plots"),
            (std::vector<std::string>{"a.png", "a.svg", "b.png", "b.svg"}));
}

TEST(Safety, InterruptedRunsLeavePreviousFilesAndNoTemporaries) {
  const std::string dir = test::temp_dir("safe-signal");
  test::write_bytes(dir + "/keep.csv", "previous\n");
  // SIGINT during the work: exit 130, nothing written.
  const std::string run = std::string(BBN_CLI) +
                          " sample --domain torus -n 20000000 --max-samples 1e8 --sigma-v inf -o " +
                          dir + "/keep.csv 2>" + dir +
                          "/err.txt & pid=$!; sleep 1; kill -INT $pid; "
                          "wait $pid; echo $? > " +
                          dir + "/rc.txt";
  ASSERT_EQ(std::system(("sh -c '" + run + "'").c_str()), 0);
  EXPECT_EQ(test::read_file(dir + "/rc.txt"), "130\n");
  EXPECT_NE(test::read_file(dir + "/err.txt").find("interrupted"), std::string::npos);
  EXPECT_EQ(test::read_file(dir + "/keep.csv"), "previous\n");
  // SIGTERM while a commit is under way: the report's temporary exists and the run waits on a
  // FIFO nobody reads; the temporary is removed and the old report stays.
  const std::string fifo = dir + "/pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  test::write_bytes(dir + "/r.json", "old report\n");
  const std::string term = std::string(BBN_CLI) + " sample --domain square -n 300 -o " + fifo +
                           " --report " + dir + "/r.json 2>" + dir +
                           "/err2.txt & pid=$!; sleep 1; kill -TERM $pid; wait $pid; echo $? > " +
                           dir + "/rc2.txt";
  ASSERT_EQ(std::system(("sh -c '" + term + "'").c_str()), 0);
  EXPECT_EQ(test::read_file(dir + "/rc2.txt"), "143\n");
  EXPECT_EQ(test::read_file(dir + "/r.json"), "old report\n");
  fs::remove(dir + "/err.txt"), fs::remove(dir + "/err2.txt");
  fs::remove(dir + "/rc.txt"), fs::remove(dir + "/rc2.txt");
  EXPECT_EQ(listing(dir), (std::vector<std::string>{"keep.csv", "pipe", "r.json"}));
}

}  // namespace bbn

namespace bbn {

// Found in review: the same file named by two outputs of one kind, /dev/stdout, a path through a
// symlinked folder, a dotfile name, and the implied PNG being the input image.
TEST(Safety, ReviewFindingsOnTargets) {
  const std::string dir = test::temp_dir("safe-review");
  ASSERT_EQ(test::run_cli("sample --domain torus -n 500 -o " + dir + "/t.csv").exit_code, 0);
  const auto twice = test::run_cli("analyze " + dir +
                                   "/t.csv --domain torus --sigma-v inf "
                                   "--spectrum " +
                                   dir + "/s.png --dda " + dir + "/s.png");
  EXPECT_EQ(twice.exit_code, 1);
  EXPECT_NE(twice.err.find("named by both --spectrum and --dda"), std::string::npos) << twice.err;
  // /dev/stdout appended to a log: the log keeps its lines (it was replaced).
  test::write_bytes(dir + "/log.csv", "earlier\n");
  const std::string append =
      std::string(BBN_CLI) + " sample --domain square -n 10 -o /dev/stdout >> " + dir + "/log.csv";
  ASSERT_EQ(std::system(append.c_str()), 0);
  EXPECT_EQ(test::read_file(dir + "/log.csv").substr(0, 12), "earlier\nx,y\n");
  // sl/../x.csv with sl a link to real/sub means real/x.csv, as the kernel resolves it.
  fs::create_directories(dir + "/real/sub");
  fs::create_symlink("real/sub", dir + "/sl");
  ASSERT_EQ(test::run_cli("sample --domain square -n 10 -o " + dir + "/sl/../x.csv").exit_code, 0);
  EXPECT_TRUE(test::file_exists(dir + "/real/x.csv"));
  EXPECT_FALSE(test::file_exists(dir + "/x.csv"));
  // A hidden file's name says its format too.
  EXPECT_NE(test::run_cli("sample --domain square -n 10 -o " + dir + "/.png").err.find(".csv"),
            std::string::npos);
  // stipple photo.png -o photo.svg: the implied photo.png is the input, and the message says so.
  const std::string img = copy_image(dir);
  const auto r = test::run_cli("stipple " + img + " -n 100 -o " + dir + "/coins.svg");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("the PNG named after -o (set it with --png)"), std::string::npos) << r.err;
  // --max-samples holds for --init points too.
  EXPECT_NE(test::run_cli("sample --domain torus --init " + dir +
                          "/t.csv --relax lloyd "
                          "--max-samples 100 -o " +
                          dir + "/l.csv")
                .err.find("--max-samples"),
            std::string::npos);
}

}  // namespace bbn
