// Morton (Z-order) codes for spatial presorting. lavapipe's BVH builder splits primitives by their
// input order, so every acceleration structure and the software BVH are built over Morton-sorted input.
#pragma once

#include "Kernels/ParallelRanges.h"
#include "Kernels/Prefetch.h"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

namespace rqv
{

// Spreads the low 21 bits of v so that two zero bits follow each.
inline std::uint64_t spreadBits21(std::uint64_t v)
{
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffull;
  v = (v | v << 16) & 0x1f0000ff0000ffull;
  v = (v | v << 8) & 0x100f00f00f00f00full;
  v = (v | v << 4) & 0x10c30c30c30c30c3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

// 63-bit code of a point given in [0, 1]^3 (clamped).
inline std::uint64_t mortonCode(double x, double y, double z)
{
  auto quantise = [](double t) {
    t = std::min(1.0, std::max(0.0, t));
    return static_cast<std::uint64_t>(t * 2097151.0);
  };
  return spreadBits21(quantise(x)) << 2 | spreadBits21(quantise(y)) << 1 | spreadBits21(quantise(z));
}

// 30-bit code of a point given in [0, 1]^3 (clamped; NaN: 0): 10 bits an axis, for sorting query points.
inline std::uint32_t mortonCode30(double x, double y, double z)
{
  auto quantise = [](double t) { return t > 0.0 ? static_cast<std::uint64_t>(std::min(t, 1.0) * 1023.0) : 0u; };
  return static_cast<std::uint32_t>(spreadBits21(quantise(x)) << 2 | spreadBits21(quantise(y)) << 1 | spreadBits21(quantise(z)));
}

// Turns per-slice counts (counts[t][k]: keys k in slice t) into each slice's first position for each key,
// key-major, slice-minor: the slices' items of one key go in slice order, which keeps a sort stable.
template <class Count>
void keyMajorStarts(std::vector<std::vector<Count>>& counts, std::size_t keys)
{
  Count running = 0;
  for (std::size_t k = 0; k < keys; ++k)
    for (std::vector<Count>& slice : counts)
    {
      const Count c = slice[k];
      slice[k] = running;
      running += c;
    }
}

// Sorts `codes` (30-bit) and permutes `order` with them, stably: two 15-bit radix passes, whose counts fit
// in L2, each split over `threads` contiguous slices (a count per slice, then each slice scatters to its
// own offsets). The scratch vectors are resized to match and may be kept by the caller between sorts.
template <class Index>
void radixSortByCode30(std::vector<std::uint32_t>& codes, std::vector<Index>& order,
  std::vector<std::uint32_t>& codeScratch, std::vector<Index>& orderScratch, unsigned threads = 1)
{
  constexpr std::size_t kDigits = std::size_t(1) << 15;
  const std::size_t n = codes.size();
  threads = static_cast<unsigned>(std::max<std::size_t>(1, std::min<std::size_t>(threads, n / 65536)));
  codeScratch.resize(n);
  orderScratch.resize(n);
  std::vector<std::vector<std::size_t>> start(threads, std::vector<std::size_t>(kDigits));
  for (int shift = 0; shift < 30; shift += 15)
  {
    parallelRanges(n, threads, [&](unsigned t, std::size_t begin, std::size_t end) {
      std::vector<std::size_t>& count = start[t];
      std::fill(count.begin(), count.end(), 0);
      for (std::size_t i = begin; i < end; ++i)
        ++count[(codes[i] >> shift) & 0x7fffu];
    });
    keyMajorStarts(start, kDigits);
    parallelRanges(n, threads, [&](unsigned t, std::size_t begin, std::size_t end) {
      std::vector<std::size_t>& next = start[t];
      for (std::size_t i = begin; i < end; ++i)
      {
        const std::size_t to = next[(codes[i] >> shift) & 0x7fffu]++;
        codeScratch[to] = codes[i];
        orderScratch[to] = order[i];
      }
    });
    codes.swap(codeScratch);
    order.swap(orderScratch);
  }
}

// The bucket count for `count` points: about eight points a bucket, its counts in L2 (at most 2^17).
inline unsigned mortonBucketBits(std::size_t count)
{
  unsigned log2 = 0;
  while (log2 < 40 && (std::size_t(1) << (log2 + 1)) <= count)
    ++log2;
  return std::max(6u, std::min(17u, log2 > 3 ? log2 - 3 : 0u));
}

// Puts `count` points (xyz triples) into buckets of the top `bits` (at most 30) of their 30-bit Morton code
// over the box that starts at `lo` (`scale` is one over its extent per axis), in bucket order, each bucket
// in input order (stable): one counting pass and one scatter of the indices into `order`, then, where
// `sorted` is given, the points gathered in that order into it. Walks from one query to the next need
// their points near each other, not a full sort (they start from the nearer of the last point's cell and
// a seed grid's anyway): a few points a bucket keep the caches as warm, for one scatter where a radix sort
// of the whole code takes two. `buckets` and `counts` are scratch the caller may keep between calls.
inline void mortonBucketOrder(const double* xyz, std::size_t count, const double lo[3], const double scale[3],
  unsigned bits, std::uint32_t* order, double* sorted, std::vector<std::uint32_t>& buckets,
  std::vector<std::vector<std::uint32_t>>& counts, unsigned threads = 1)
{
  const std::size_t size = std::size_t(1) << bits;
  const unsigned shift = 30 - bits;
  threads = static_cast<unsigned>(std::max<std::size_t>(1, std::min<std::size_t>(threads, count / 65536)));
  buckets.resize(count);
  counts.resize(threads);
  parallelRanges(count, threads, [&](unsigned t, std::size_t begin, std::size_t end) {
    std::vector<std::uint32_t>& histogram = counts[t];
    histogram.assign(size, 0);
    for (std::size_t i = begin; i < end; ++i)
    {
      const std::uint32_t bucket = mortonCode30((xyz[3 * i] - lo[0]) * scale[0], (xyz[3 * i + 1] - lo[1]) * scale[1],
                                     (xyz[3 * i + 2] - lo[2]) * scale[2]) >> shift;
      buckets[i] = bucket;
      ++histogram[bucket];
    }
  });
  keyMajorStarts(counts, size); // (equal buckets keep their input order)
  parallelRanges(count, threads, [&](unsigned t, std::size_t begin, std::size_t end) {
    std::uint32_t* next = counts[t].data();
    for (std::size_t i = begin; i < end; ++i)
    {
      const std::uint32_t to = next[buckets[i]]++;
      order[to] = static_cast<std::uint32_t>(i);
    }
  });
  if (!sorted)
    return;
  parallelRanges(count, threads, [&](unsigned, std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k)
    {
      if (k + 16 < end) // a read at random: fetched 16 points ahead so that several are in flight
        prefetchLine(xyz + 3 * std::size_t(order[k + 16]));
      const double* from = xyz + 3 * std::size_t(order[k]);
      double* out = sorted + 3 * k;
      out[0] = from[0], out[1] = from[1], out[2] = from[2];
    }
  });
}

// The permutation that sorts `centres` (xyz triples) along the Morton curve over their bounds.
inline std::vector<std::uint32_t> mortonOrder(const std::vector<float>& centres)
{
  const std::size_t n = centres.size() / 3;
  float lo[3] = { 0, 0, 0 }, hi[3] = { 0, 0, 0 };
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
    {
      const float v = centres[3 * i + a];
      lo[a] = i == 0 ? v : std::min(lo[a], v);
      hi[a] = i == 0 ? v : std::max(hi[a], v);
    }
  double scale[3];
  for (int a = 0; a < 3; ++a)
    scale[a] = hi[a] > lo[a] ? 1.0 / (double(hi[a]) - lo[a]) : 0.0;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  for (std::size_t i = 0; i < n; ++i)
    keyed[i] = { mortonCode((centres[3 * i] - lo[0]) * scale[0], (centres[3 * i + 1] - lo[1]) * scale[1],
                   (centres[3 * i + 2] - lo[2]) * scale[2]),
      static_cast<std::uint32_t>(i) };
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i)
    order[i] = keyed[i].second;
  return order;
}

} // namespace rqv
