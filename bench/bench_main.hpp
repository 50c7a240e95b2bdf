#pragma once
// main() of the Google Benchmark programs that can also dump their input data for a Python peer:
// `--<flag> FILE` writes the floats to FILE (raw float32) and is removed before benchmark sees
// the arguments.

#include <benchmark/benchmark.h>

#include <cstring>
#include <fstream>
#include <functional>
#include <vector>

namespace omnidp::bench {

inline int run_benchmarks(int argc, char** argv, const char* dump_flag,
                          const std::function<void(std::ofstream&)>& dump) {
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], dump_flag) == 0 && i + 1 < argc) {
      std::ofstream out(argv[++i], std::ios::binary);
      dump(out);
      continue;
    }
    args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

/// Writes floats as raw float32.
inline void write_floats(std::ofstream& out, const std::vector<float>& v) {
  out.write(reinterpret_cast<const char*>(v.data()),
            static_cast<std::streamsize>(v.size() * sizeof(float)));
}

}  // namespace omnidp::bench
