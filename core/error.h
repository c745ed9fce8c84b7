// Errors: bad external input throws transteleop::Error with a message that says what failed,
// what was expected, what was found and a hint; programmer errors abort with file:line
// (TT_CHECK stays on in release builds).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace transteleop {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// Builds a message from streamable parts: throw Error(str("joint '", name, "': ..."));
template <typename... Parts>
std::string str(const Parts&... parts) {
  std::ostringstream os;
  (os << ... << parts);
  return os.str();
}

[[noreturn]] inline void check_failed(const char* file, int line, const char* cond,
                                      const std::string& msg) {
  std::fprintf(stderr, "%s:%d: check failed: %s %s\n", file, line, cond, msg.c_str());
  std::abort();
}

}  // namespace transteleop

#define TT_CHECK(cond, ...)                                                               \
  do {                                                                                    \
    if (!(cond)) ::transteleop::check_failed(__FILE__, __LINE__, #cond,                   \
                                             ::transteleop::str("" __VA_OPT__(, ) __VA_ARGS__)); \
  } while (0)
