#pragma once
/// @file parallel.hpp
/// @brief parallel_for over worker threads, each with its own index (for per-thread
/// workspaces such as a Simulator). Exceptions are rethrown in the caller (first one wins).
#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace turbojav {

/// Number of worker threads for `requested` (0 = all hardware threads).
inline int resolve_threads(int requested) {
  const int hw = std::max(1u, std::thread::hardware_concurrency());
  return requested <= 0 ? hw : requested;
}

/// Run fn(worker, i) for i in [0, n) on `threads` workers (dynamic scheduling).
inline void parallel_for(int n, int threads, const std::function<void(int, int)>& fn) {
  threads = std::max(1, std::min(resolve_threads(threads), n));
  if (threads == 1) {
    for (int i = 0; i < n; ++i) fn(0, i);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr err;
  std::mutex m;
  std::vector<std::thread> pool;
  for (int w = 0; w < threads; ++w)
    pool.emplace_back([&, w] {
      for (int i = next++; i < n; i = next++) {
        try {
          fn(w, i);
        } catch (...) {
          std::lock_guard<std::mutex> lock(m);
          if (!err) err = std::current_exception();
          next = n;
        }
      }
    });
  for (auto& t : pool) t.join();
  if (err) std::rethrow_exception(err);
}

}  // namespace turbojav
