// The project's one way to time (the kernel library, the VTK module, the tools): seconds of the steady clock
// since the stopwatch was made or restarted.
#pragma once

#include <chrono>

namespace rqv
{

class Stopwatch
{
public:
  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  void restart() { start_ = Clock::now(); }

private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_ = Clock::now();
};

} // namespace rqv
