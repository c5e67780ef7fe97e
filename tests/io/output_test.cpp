// The output layer: all outputs or none, previous files untouched on failure, special files
// written through, symlinks followed, inputs and mismatched extensions refused.
#include "bbn/io/output.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>

#include "bbn/core/error.hpp"
#include "support/helpers.hpp"
#include "support/images.hpp"

namespace bbn {

namespace fs = std::filesystem;

namespace {
using test::error_of;
std::size_t entries(const std::string& dir) {
  return std::size_t(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}
}  // namespace

TEST(OutputSet, WritesNothingUntilCommitThenEverything) {
  const std::string dir = test::temp_dir("out-all");
  io::OutputSet out;
  out.plan(dir + "/a.csv", io::Format::Csv, "-o");
  out.put(dir + "/a.csv", io::Format::Csv, "x,y\n");
  out.put(dir + "/r.json", io::Format::Json, "{}\n");
  EXPECT_EQ(entries(dir), 0u);
  out.commit();
  EXPECT_EQ(test::read_file(dir + "/a.csv"), "x,y\n");
  EXPECT_EQ(test::read_file(dir + "/r.json"), "{}\n");
  EXPECT_EQ(entries(dir), 2u);  // no temporaries left
}

TEST(OutputSet, AFailedCommitLeavesEveryPreviousFileAsItWas) {
  const std::string dir = test::temp_dir("out-fail");
  test::write_bytes(dir + "/a.csv", "old a\n");
  fs::create_directories(dir + "/sub");
  io::OutputSet out;
  out.plan(dir + "/a.csv", io::Format::Csv, "-o");
  out.plan(dir + "/sub/r.json", io::Format::Json, "--report");
  out.put(dir + "/a.csv", io::Format::Csv, "new a\n");
  out.put(dir + "/sub/r.json", io::Format::Json, "{}\n");
  fs::remove_all(dir + "/sub");  // the second folder vanishes between the plan and the commit
  const std::string e = error_of([&] { out.commit(); });
  EXPECT_NE(e.find("sub/r.json"), std::string::npos) << e;
  EXPECT_EQ(test::read_file(dir + "/a.csv"), "old a\n");
  EXPECT_EQ(entries(dir), 1u);  // the first output's temporary was removed
}

TEST(OutputSet, TargetsAreCheckedBeforeTheWork) {
  const std::string dir = test::temp_dir("out-plan");
  test::write_bytes(dir + "/in.png", "input");
  io::OutputSet out;
  out.add_input(dir + "/in.png");
  auto plan = [&](const std::string& p, io::Format f) {
    return error_of([&] { out.plan(p, f, "-o"); });
  };
  EXPECT_NE(plan(dir + "/in.png", io::Format::Png).find("one of this run's inputs"),
            std::string::npos);
  // The same input through a symlink and through a hard link.
  fs::create_symlink(dir + "/in.png", dir + "/link.png");
  EXPECT_NE(plan(dir + "/link.png", io::Format::Png).find("inputs"), std::string::npos);
  fs::create_hard_link(dir + "/in.png", dir + "/hard.png");
  EXPECT_NE(plan(dir + "/hard.png", io::Format::Png).find("inputs"), std::string::npos);
  EXPECT_NE(plan(dir + "/out.png", io::Format::Csv).find("ending in .csv"), std::string::npos);
  EXPECT_NE(plan(dir + "/out.txt", io::Format::Csv).find("ending in .csv"), std::string::npos);
  EXPECT_NE(plan(dir, io::Format::Csv).find("is a folder"), std::string::npos);
  EXPECT_NE(plan(dir + "/no/p.csv", io::Format::Csv).find("does not exist"), std::string::npos);
  EXPECT_NE(plan("", io::Format::Csv).find("needs a file name"), std::string::npos);
  EXPECT_EQ(plan(dir + "/noext", io::Format::Csv), "no error");
  EXPECT_EQ(plan(dir + "/UPPER.CSV", io::Format::Csv), "no error");
  EXPECT_NE(plan(dir + "/./noext", io::Format::Csv).find("named by both"), std::string::npos);
  EXPECT_EQ(plan("-", io::Format::Csv), "no error");
  EXPECT_NE(plan("-", io::Format::Json).find("only one output"), std::string::npos);
  EXPECT_EQ(entries(dir), 3u);  // planning wrote nothing
}

TEST(OutputSet, SpecialFilesAreWrittenThroughNotReplaced) {
  const std::string dir = test::temp_dir("out-special");
  // A FIFO: the bytes arrive at its reader and it stays a FIFO.
  const std::string fifo = dir + "/pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string got = dir + "/got";
  const std::string reader = "cat " + fifo + " > " + got + " &";
  ASSERT_EQ(std::system(reader.c_str()), 0);
  io::write_output(fifo, io::Format::Csv, "through the pipe\n");
  for (int i = 0; i < 100 && test::read_file(got).empty(); ++i) ::usleep(20000);
  EXPECT_EQ(test::read_file(got), "through the pipe\n");
  EXPECT_TRUE(fs::is_fifo(fifo));
  // A character device: a null device node of our own (never the system's /dev/null, which a
  // regression would replace); skipped where device nodes cannot be made.
  const std::string dev = dir + "/null";
  if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) return;
  io::write_output(dev, io::Format::Png, "bytes");  // no extension check on a device either
  EXPECT_TRUE(fs::is_character_file(dev));
  EXPECT_EQ(entries(dir), 3u);
}

TEST(OutputSet, SymlinksAreFollowedAndKept) {
  const std::string dir = test::temp_dir("out-link");
  fs::create_directories(dir + "/real");
  test::write_bytes(dir + "/real/t.csv", "old\n");
  ::chmod((dir + "/real/t.csv").c_str(), 0640);
  fs::create_symlink("real/t.csv", dir + "/l.csv");
  fs::create_symlink("l.csv", dir + "/ll.csv");  // a chain of two
  io::write_output(dir + "/ll.csv", io::Format::Csv, "new\n");
  EXPECT_TRUE(fs::is_symlink(dir + "/ll.csv"));
  EXPECT_TRUE(fs::is_symlink(dir + "/l.csv"));
  EXPECT_EQ(test::read_file(dir + "/real/t.csv"), "new\n");
  EXPECT_EQ(fs::status(dir + "/real/t.csv").permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  // A dangling link creates its target.
  fs::create_symlink("real/new.csv", dir + "/d.csv");
  io::write_output(dir + "/d.csv", io::Format::Csv, "made\n");
  EXPECT_EQ(test::read_file(dir + "/real/new.csv"), "made\n");
  // A loop is an error, not a hang.
  fs::create_symlink("loop2.csv", dir + "/loop1.csv");
  fs::create_symlink("loop1.csv", dir + "/loop2.csv");
  EXPECT_NE(error_of([&] {
              io::write_output(dir + "/loop1.csv", io::Format::Csv, "x");
            }).find("symbolic links"),
            std::string::npos);
}

TEST(TemporaryFile, IsRenamedIntoPlaceOnCommitAndRemovedOtherwise) {
  const std::string dir = test::temp_dir("out-tempfile");
  const std::string target = dir + "/v.avi";
  test::write_bytes(target, "old");
  ::chmod(target.c_str(), 0600);
  {
    io::TemporaryFile t(target, io::Format::Avi, "--video");
    EXPECT_EQ(fs::path(t.path()).parent_path(), fs::path(dir));
    EXPECT_EQ(fs::path(t.path()).extension(), ".avi");  // the encoder picks its container by it
    EXPECT_TRUE(test::file_exists(t.path()));
    test::write_bytes(t.path(), "new");
    EXPECT_EQ(test::read_file(target), "old");
  }  // not committed: removed, the target as it was
  EXPECT_EQ(test::read_file(target), "old");
  EXPECT_EQ(entries(dir), 1u);
  io::TemporaryFile t(target, io::Format::Avi, "--video");
  test::write_bytes(t.path(), "new");
  t.commit();
  EXPECT_TRUE(t.committed());
  EXPECT_EQ(test::read_file(target), "new");
  struct stat st {};
  ASSERT_EQ(::stat(target.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);  // a replaced file keeps its mode
  EXPECT_EQ(entries(dir), 1u);
  // The checks of OutputSet::plan, and no replacing of what a rename cannot replace.
  EXPECT_NE(error_of([&] {
              io::TemporaryFile x(dir + "/v.mp4", io::Format::Avi, "--video");
            }).find("give it a name ending in .avi"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              io::TemporaryFile x(target, io::Format::Avi, "--video", {target});
            }).find("is one of this run's inputs"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              io::TemporaryFile x("-", io::Format::Avi, "--video");
            }).find("name a regular file"),
            std::string::npos);
  ASSERT_EQ(::mkfifo((dir + "/f.avi").c_str(), 0600), 0);
  EXPECT_NE(error_of([&] {
              io::TemporaryFile x(dir + "/f.avi", io::Format::Avi, "--video");
            }).find("name a regular file"),
            std::string::npos);
}

TEST(TemporaryFile, StaysRegisteredAcrossAnOutputSetCommit) {
  // The encoder's temporary is alive while a report is committed: that commit must not drop it
  // from the signal handler's registry, nor remove it.
  const std::string dir = test::temp_dir("out-tempfile-commit");
  io::TemporaryFile t(dir + "/v.avi", io::Format::Avi, "--video");
  io::write_output(dir + "/r.json", io::Format::Json, "{}\n");
  EXPECT_TRUE(test::file_exists(t.path()));
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    io::install_interrupt_handlers();
    ::raise(SIGTERM);
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_EQ(WEXITSTATUS(status), 143);
  EXPECT_FALSE(test::file_exists(t.path()));  // the child's handler removed it
  EXPECT_TRUE(test::file_exists(dir + "/r.json"));
}

}  // namespace bbn
