// The CPU check of every demlab executable: the build targets one x86-64 level (CMake DEMLAB_ARCH,
// x86-64-v3 by default: AVX, AVX2, FMA, BMI2), and on a CPU without those instructions the first one
// would stop a run with SIGILL at some random point. This runs before main and before the program's own
// static initialisers (constructor priority 101), is compiled for the baseline x86-64 whatever the
// build's level, and names what is missing and how to build for such a CPU. Compiled into each
// executable (an interface source of demlab_util), so no executable can leave it out.
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace {

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
__attribute__((constructor(101), target("arch=x86-64"))) void demlab_require_build_cpu() {
  __builtin_cpu_init();
  char missing[128] = "";  // no std::string: nothing here may run code built for the higher level
#if defined(__AVX__)
  if (!__builtin_cpu_supports("avx")) std::strcat(missing, " avx");
#endif
#if defined(__AVX2__)
  if (!__builtin_cpu_supports("avx2")) std::strcat(missing, " avx2");
#endif
#if defined(__FMA__)
  if (!__builtin_cpu_supports("fma")) std::strcat(missing, " fma");
#endif
#if defined(__BMI2__)
  if (!__builtin_cpu_supports("bmi2")) std::strcat(missing, " bmi2");
#endif
#if defined(__AVX512F__)
  if (!__builtin_cpu_supports("avx512f")) std::strcat(missing, " avx512f");
#endif
#if defined(__AVX512VL__)
  if (!__builtin_cpu_supports("avx512vl")) std::strcat(missing, " avx512vl");
#endif
#if defined(__AVX512BW__)
  if (!__builtin_cpu_supports("avx512bw")) std::strcat(missing, " avx512bw");
#endif
#if defined(__AVX512DQ__)
  if (!__builtin_cpu_supports("avx512dq")) std::strcat(missing, " avx512dq");
#endif
  if (missing[0] == 0) return;
  std::fprintf(stderr,
               "demlab: this build needs CPU instructions this machine lacks:%s. It was built for another CPU "
               "level (CMake DEMLAB_ARCH, or DEMLAB_NATIVE=ON on another machine); rebuild here, e.g. with "
               "-DDEMLAB_ARCH=x86-64-v2 or -DDEMLAB_NATIVE=ON (docs/performance.md, Builds).\n",
               missing);
  std::_Exit(EXIT_FAILURE);
}
#endif

}  // namespace
