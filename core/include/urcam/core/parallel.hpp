#pragma once
/// @file
/// Splitting a loop over contiguous blocks of items between threads: the clearance queries of
/// stage 1 and of the path NLP, each block with an evaluator of its own (no shared state).

#include <algorithm>
#include <array>
#include <thread>

namespace urcam::detail {

/// Most threads run_blocks starts.
inline constexpr int kMaxBlocks = 64;

/// Runs f(t, begin, end) on the t-th of `threads` contiguous blocks of [0, n) (sizes differ by at
/// most one; threads clamped to [1, min(n, kMaxBlocks)]): block 0 on the calling thread, the
/// others each on a thread of its own, joined before returning. A block whose thread cannot be
/// started runs on the calling thread afterwards (still with its own t, so that f's per-block
/// state is never shared). f must not throw. Returns whether every f returned true.
template <typename F>
bool run_blocks(int threads, int n, F&& f) {
  threads = std::clamp(threads, 1, std::clamp(n, 1, kMaxBlocks));
  auto begin = [&](int t) { return static_cast<int>(static_cast<long long>(n) * t / threads); };
  if (threads == 1) return f(0, 0, n);
  std::array<std::thread, kMaxBlocks> pool;
  std::array<bool, kMaxBlocks> ok{};
  std::array<bool, kMaxBlocks> started{};
  for (int t = 1; t < threads; ++t) {
    const auto u = static_cast<std::size_t>(t);
    try {
      pool[u] = std::thread([&, t, u] { ok[u] = f(t, begin(t), begin(t + 1)); });
      started[u] = true;
    } catch (...) {  // no thread (resources): this block runs below
    }
  }
  bool all = f(0, 0, begin(1));
  for (int t = 1; t < threads; ++t) {
    const auto u = static_cast<std::size_t>(t);
    if (started[u]) {
      pool[u].join();
    } else {
      ok[u] = f(t, begin(t), begin(t + 1));
    }
    all = all && ok[u];
  }
  return all;
}

}  // namespace urcam::detail
