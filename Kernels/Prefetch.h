// A hint that memory will be read soon, for the host code's walks and gathers whose next reads are known
// a few items ahead but are near, not next to, each other (the hardware's prefetch misses them).
#pragma once

namespace rqv
{

inline void prefetchLine(const void* p)
{
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(p);
#else
  (void)p; // no such hint on this compiler
#endif
}

} // namespace rqv
