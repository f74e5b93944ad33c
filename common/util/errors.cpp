#include "util/errors.hpp"

#include <cstdio>
#include <cstdlib>

namespace demlab {

void assertion_failed(const char* expr, const char* file, int line, const char* msg) {
  std::fprintf(stderr, "demlab: internal error (please report): %s:%d: assertion '%s' failed: %s\n",
               file, line, expr, msg);
  std::abort();
}

}  // namespace demlab
