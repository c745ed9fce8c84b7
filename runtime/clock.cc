#include "runtime/clock.h"

#include <thread>

namespace transteleop {

double SteadyClock::now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - origin_).count();
}

void SteadyClock::sleep_until(double t_s) {
  const auto target = origin_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(t_s));
  std::this_thread::sleep_until(target);
}

}  // namespace transteleop
