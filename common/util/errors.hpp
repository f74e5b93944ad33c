// Error types shared by every demlab target.
//
// Two kinds of failure, kept apart as preCICE does:
//  * InputError: the user gave something the program cannot use (scenario key, CLI flag, message).
//    The text names the file/key/message, the value and the allowed range or a fix.
//  * DEMLAB_ASSERT: a programmer error (broken invariant). Active in debug and CI builds.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace demlab {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

// Builds "<where>: <key> = <value> is out of range; allowed: <range>" style messages.
template <class T>
std::string range_message(const std::string& where, const std::string& key, const T& value,
                          const std::string& allowed) {
  std::ostringstream os;
  os << where << ": '" << key << "' = " << value << " is not allowed; " << allowed;
  return os.str();
}

[[noreturn]] void assertion_failed(const char* expr, const char* file, int line, const char* msg);

}  // namespace demlab

#if defined(DEMLAB_ENABLE_ASSERTS) || !defined(NDEBUG)
#define DEMLAB_ASSERT(expr, msg)                                                  \
  do {                                                                            \
    if (!(expr)) ::demlab::assertion_failed(#expr, __FILE__, __LINE__, (msg));    \
  } while (0)
#else
#define DEMLAB_ASSERT(expr, msg) \
  do {                           \
  } while (0)
#endif
