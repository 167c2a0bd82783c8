// Each fuzzer runs Glint's parallel loops on the calling thread alone, so that a bounded run
// (scripts/fuzz: a fixed seed and count) explores the same inputs on every run and machine.
// libFuzzer steers by coverage, and TBB's inlined templates are instrumented with the rest: where
// a loop split differently across threads from one run to the next, so did the coverage, and CI's
// seed-1 run of fuzz_image explored other inputs than the same command here. The code paths run
// are the same on one thread; only their interleaving is not explored (ASan does not check that).
#pragma once
#include <tbb/global_control.h>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  static tbb::global_control oneThread(tbb::global_control::max_allowed_parallelism, 1);
  return 0;
}
