// The message of the transteleop::Error that f throws, or "" when f returns: lets a test check
// what a rejection says (origin, key, expectation, finding) with one EXPECT on the text.
#pragma once

#include <functional>
#include <string>

#include "core/error.h"

namespace transteleop::testing {

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace transteleop::testing
