// What only tests and benchmarks read of a HostLocator: the last call's counters and what its records
// hold. Internal: product code (Mapper/, Plugin/) never includes this header.
#pragma once

#include "Kernels/host/HostLocator.h"

namespace rqv
{

struct HostLocatorInspection
{
  // Counters of the last locate().
  static const HostLocatorStatistics& lastStatistics(const HostLocator& h) { return h.statistics_; }
  static std::int64_t neighbour(const HostLocator& h, std::size_t cell, int face) { return h.neighbour(cell, face); }
  static bool outsideByPlanes(const HostLocator& h, std::size_t cell, const double xyz[3]) { return h.outsideByPlanes(cell, xyz); }
  static std::size_t steppedTetCount(const HostLocator& h) { return h.steppedTetCount(); }
  static std::size_t affineCellCount(const HostLocator& h) { return h.affineCellCount(); }
  static std::size_t steppedCellCount(const HostLocator& h) { return h.steppedCellCount(); }
};

} // namespace rqv
