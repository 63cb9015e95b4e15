#include "commands.h"

#ifdef __GLIBC__
#include <malloc.h>
#endif

int main(int argc, char** argv) {
#ifdef __GLIBC__
  // A 128-ring sweep is 2-3 MB and the passes make and free thousands of
  // them. glibc maps such blocks one by one (and trims the heap), so each
  // new sweep was touched in fresh pages: page faults were 9 % of the
  // batch's re-matching in perf. Up to 32 MB (glibc's largest threshold)
  // they now come from the heap, and freed memory is kept for the next one.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
  return lvicalib::cli::Main(argc, argv);
}
