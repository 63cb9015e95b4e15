// Output files: written under temporary names, moved into place only when
// complete, removed on failure and on SIGINT/SIGTERM; the --out folder is
// refused when not empty unless forced; write failures name the file.
#include "lvicalib/output_files.h"

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

namespace lvicalib {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("lvicalib_output_files_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> Entries(const fs::path& d) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(d)) names.push_back(e.path().filename().string());
  return names;
}

TEST(OutputFolder, CreatedWhenMissingAndRefusedWhenNotEmptyUnlessForced) {
  const fs::path d = FreshDir("folder");
  ASSERT_TRUE(PrepareOutputFolder((d / "a" / "b").string(), {}).ok());
  EXPECT_TRUE(fs::is_directory(d / "a" / "b"));
  EXPECT_TRUE(Entries(d / "a" / "b").empty()) << "the write probe must not stay";
  // An empty folder is accepted as it is.
  EXPECT_TRUE(PrepareOutputFolder((d / "a" / "b").string(), {}).ok());

  std::ofstream(d / "a" / "b" / "notes.txt") << "the user's";
  OutputFolderOptions o;
  o.own_files = {"results.yaml"};
  const Status refused = PrepareOutputFolder((d / "a" / "b").string(), o);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find((d / "a" / "b").string()), std::string::npos) << refused.message();
  EXPECT_NE(refused.message().find("not empty (1 entries: notes.txt)"), std::string::npos) << refused.message();
  EXPECT_NE(refused.message().find("--force"), std::string::npos) << refused.message();
  EXPECT_NE(refused.message().find("results.yaml"), std::string::npos) << refused.message();
  o.force = true;
  EXPECT_TRUE(PrepareOutputFolder((d / "a" / "b").string(), o).ok());
  EXPECT_EQ(Read(d / "a" / "b" / "notes.txt"), "the user's");
  fs::remove_all(d);
}

TEST(OutputFolder, NamesTheCauseOfAPathThatCannotBeAFolder) {
  const fs::path d = FreshDir("notafolder");
  fs::create_directories(d);
  std::ofstream(d / "file") << "x";
  const Status s1 = PrepareOutputFolder((d / "file").string(), {});
  ASSERT_FALSE(s1.ok());
  EXPECT_NE(s1.message().find("exists and is not a folder"), std::string::npos) << s1.message();
  const Status s2 = PrepareOutputFolder((d / "file" / "sub").string(), {});
  ASSERT_FALSE(s2.ok());
  EXPECT_NE(s2.message().find((d / "file" / "sub").string() + ": cannot create the folder"), std::string::npos)
      << s2.message();
  EXPECT_FALSE(PrepareOutputFolder("", {}).ok());
  fs::remove_all(d);
}

TEST(OutputFolder, RefusesWhenTheDiskHasLessSpaceThanTheOutputNeeds) {
  const fs::path d = FreshDir("space");
  OutputFolderOptions o;
  o.min_free_bytes = uint64_t{1} << 62;  // 4.6 EB: more than any disk holds
  const Status s = PrepareOutputFolder(d.string(), o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("MB free on that filesystem, and the output needs about"), std::string::npos)
      << s.message();
  fs::remove_all(d);
}

TEST(OutputFile, ReplacesTheFinalFileOnlyWhenComplete) {
  const fs::path d = FreshDir("replace");
  fs::create_directories(d);
  const fs::path final_path = d / "results.yaml";
  std::ofstream(final_path) << "old";
  {
    auto out = OutputFile::Create(final_path.string());
    ASSERT_TRUE(out.ok()) << out.status().message();
    std::fprintf((*out)->stream(), "new");
    EXPECT_EQ(Read(final_path), "old") << "the final name changes only on Commit";
    // Dropped without Commit (a failure elsewhere): no temporary stays.
  }
  EXPECT_EQ(Read(final_path), "old");
  EXPECT_EQ(Entries(d), std::vector<std::string>{"results.yaml"});
  ASSERT_TRUE(WriteFileAtomically(final_path.string(), "new").ok());
  EXPECT_EQ(Read(final_path), "new");
  EXPECT_EQ(Entries(d), std::vector<std::string>{"results.yaml"});
  fs::remove_all(d);
}

TEST(OutputFile, AWriteBeyondTheFileSizeLimitIsAnErrorNamingTheFile) {
  // RLIMIT_FSIZE makes write() fail as a full disk does (EFBIG instead of
  // ENOSPC), without needing a small filesystem.
  const fs::path d = FreshDir("fsize");
  fs::create_directories(d);
  const fs::path final_path = d / "big.csv";
  std::ofstream(final_path) << "old";
  rlimit saved;
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  signal(SIGXFSZ, SIG_IGN);
  rlimit small = saved;
  small.rlim_cur = 64 * 1024;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  Status st;
  {
    auto out = OutputFile::Create(final_path.string());
    ASSERT_TRUE(out.ok());
    const std::string block(1 << 20, 'x');
    st = (*out)->Write(block.data(), block.size());
    if (st.ok()) st = (*out)->Commit();
  }
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &saved), 0);
  signal(SIGXFSZ, SIG_DFL);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find(final_path.string() + ": cannot write: File too large"), std::string::npos)
      << st.message();
  EXPECT_NE(st.message().find("MB left on that filesystem"), std::string::npos) << st.message();
  EXPECT_EQ(Read(final_path), "old") << "a failed write must not replace the existing file";
  EXPECT_EQ(Entries(d), std::vector<std::string>{"big.csv"});
  fs::remove_all(d);
}

TEST(OutputFile, SigintAndSigtermRemoveTheTemporaryNames) {
  for (int sig : {SIGINT, SIGTERM}) {
    const fs::path d = FreshDir("signal" + std::to_string(sig));
    fs::create_directories(d);
    int ready[2];
    ASSERT_EQ(pipe(ready), 0);
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      InstallInterruptCleanup();
      auto a = OutputFile::Create((d / "a.csv").string());
      auto b = OutputFile::Create((d / "b.csv").string());
      if (!a.ok() || !b.ok()) _exit(3);
      std::fprintf((*a)->stream(), "partial");
      std::fflush((*a)->stream());
      if (write(ready[1], "r", 1) != 1) _exit(4);
      for (;;) pause();
    }
    char c;
    ASSERT_EQ(read(ready[0], &c, 1), 1);
    close(ready[0]);
    close(ready[1]);
    EXPECT_EQ(Entries(d).size(), 2u) << "both temporaries exist before the signal";
    kill(pid, sig);
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << "the signal still ends the process";
    EXPECT_TRUE(Entries(d).empty()) << "no partial output after signal " << sig;
    fs::remove_all(d);
  }
}

}  // namespace
}  // namespace lvicalib
