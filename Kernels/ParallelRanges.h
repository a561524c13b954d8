// One helper for the host code's threads: [0, count) split into contiguous ranges, one a thread.
// Contiguous, ascending ranges are what lets the radix sort and the reference grid's bin lists come out
// as a single thread would make them (each range's results go after the ranges before it).
#pragma once

#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

namespace rqv
{

// The threads for `items` of host work: one under 2^16 (threads cost more than they save there), else
// every core.
inline unsigned threadsFor(std::size_t items)
{
  return items < (std::size_t(1) << 16) ? 1u : std::max(1u, std::thread::hardware_concurrency());
}

// Runs body(t, begin, end) for range t of `threads` (at most `count`, at least 1) over [0, count), range 0
// on the calling thread.
template <class Body>
void parallelRanges(std::size_t count, unsigned threads, Body&& body)
{
  threads = static_cast<unsigned>(std::max<std::size_t>(1, std::min<std::size_t>(threads, count)));
  std::vector<std::thread> workers;
  for (unsigned t = 1; t < threads; ++t)
    workers.emplace_back([&body, t, count, threads] { body(t, count * t / threads, count * (t + 1) / threads); });
  body(0u, std::size_t(0), count / threads);
  for (std::thread& w : workers)
    w.join();
}

} // namespace rqv
