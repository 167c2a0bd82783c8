// Each fuzzer runs Glint's parallel loops on the calling thread alone, to take thread scheduling
// out of what a bounded run (scripts/fuzz: a fixed seed and count) depends on. libFuzzer steers by
// coverage, and TBB's inlined templates are instrumented with the rest: where a loop split
// differently across threads from one run to the next, so did the coverage, and CI's seed-1 run
// of fuzz_image explored other inputs than the same command here (two seed-1 runs of 700 inputs
// kept 359 and 354 units, different ones; on one thread the same 355). It is not the only source:
// fuzz_scene's runs still differ from one run to the next. The code paths run are the same on one
// thread; only their interleaving is not explored (ASan does not check that).
#pragma once
#include <tbb/global_control.h>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  static tbb::global_control oneThread(tbb::global_control::max_allowed_parallelism, 1);
  return 0;
}
