// A main for the fuzz targets without libFuzzer: runs LLVMFuzzerTestOneInput
// on every file of the folders (or files) given, so that the inputs the
// fuzzers found are regression tests in the ordinary build
// (fuzz_regression_test) and under the sanitizers. A failing input aborts,
// as it did under the fuzzer. So does one after which the process's peak
// resident memory exceeds the fuzzers' limit (tools/fuzz.sh's
// -rss_limit_mb, libFuzzer's default of 2048 MB): an out-of-memory the
// fuzzer found fails here too.
#include <sys/resource.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv);
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

// tools/fuzz.sh's -rss_limit_mb.
constexpr long kRssLimitMb = 2048;

int main(int argc, char** argv) {
  LLVMFuzzerInitialize(&argc, &argv);
  int inputs = 0;
  for (int i = 1; i < argc; ++i) {
    std::vector<std::filesystem::path> files;
    if (std::filesystem::is_directory(argv[i])) {
      for (const auto& e : std::filesystem::directory_iterator(argv[i])) files.push_back(e.path());
    } else {
      files.emplace_back(argv[i]);
    }
    for (const auto& f : files) {
      std::ifstream in(f, std::ios::binary);
      if (!in) {
        std::fprintf(stderr, "%s: cannot be read\n", f.c_str());
        return 2;
      }
      const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      std::printf("%s (%zu bytes)\n", f.c_str(), bytes.size());
      std::fflush(stdout);
      LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
      rusage u{};
      getrusage(RUSAGE_SELF, &u);
      const long peak_mb = u.ru_maxrss / 1024;  // KiB on Linux
      if (peak_mb > kRssLimitMb) {
        std::fprintf(stderr, "%s: peak resident memory %ld MB after it, above the fuzzers' %ld MB\n",
                     f.c_str(), peak_mb, kRssLimitMb);
        std::abort();
      }
      ++inputs;
    }
  }
  std::printf("%d inputs replayed without a failure\n", inputs);
  return inputs > 0 ? 0 : 2;  // an empty folder is a broken test, not a pass
}
