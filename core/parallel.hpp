#pragma once
/// \file parallel.hpp
/// The one wrapper over TBB. Parallel code writes by index into pre-sized outputs, so results do
/// not depend on the thread count or scheduling.

#include <algorithm>
#include <cstddef>
#include <exception>
#include <memory>
#include <optional>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

namespace vgrade {

/// Whether to run a loop on the TBB pool or on the calling thread.
enum class ExecutionPolicy { Seq, Par };

/// Parallel when the work is big enough to pay for scheduling.
inline ExecutionPolicy auto_policy(std::size_t n, std::size_t threshold = 64) {
  return n >= threshold ? ExecutionPolicy::Par : ExecutionPolicy::Seq;
}

/// Calls f(i) for i in [0, n). f must only write to slots owned by i.
template <typename F>
void for_each_index(std::size_t n, F&& f, ExecutionPolicy policy = ExecutionPolicy::Par,
                    std::size_t grain = 1) {
  if (policy == ExecutionPolicy::Seq || n <= 1) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) f(i);
                    });
}

/// Calls f(begin, end) over chunks of [0, n); for loops that keep per-chunk state (an OpenVDB
/// accessor, a scratch buffer).
template <typename F>
void for_each_range(std::size_t n, F&& f, ExecutionPolicy policy = ExecutionPolicy::Par,
                    std::size_t grain = 256) {
  if (policy == ExecutionPolicy::Seq || n <= grain) {
    if (n > 0) f(std::size_t{0}, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                    [&](const tbb::blocked_range<std::size_t>& r) { f(r.begin(), r.end()); });
}

/// Calls a() and b(), at once on the pool (each may run parallel loops of its own), or one
/// after the other with ExecutionPolicy::Seq, where b is skipped when a throws. With Par both
/// run to their end. Then an exception of a is rethrown, else one of b: which error surfaces
/// does not depend on timing.
template <typename A, typename B>
void run_both(A&& a, B&& b, ExecutionPolicy policy = ExecutionPolicy::Par) {
  std::exception_ptr error_a, error_b;
  const auto guarded = [](auto& f, std::exception_ptr& error) {
    try {
      f();
    } catch (...) {
      error = std::current_exception();
    }
  };
  if (policy == ExecutionPolicy::Seq) {
    guarded(a, error_a);
    if (!error_a) guarded(b, error_b);
  } else {
    tbb::parallel_invoke([&] { guarded(a, error_a); }, [&] { guarded(b, error_b); });
  }
  if (error_a) std::rethrow_exception(error_a);
  if (error_b) std::rethrow_exception(error_b);
}

/// Calls consume(produce(i)) for i in [0, n): produce on the pool, at most `window` indices at
/// a time (0: four per worker thread), and consume one call at a time in index order, each as
/// soon as every earlier index is consumed, so results stream out without all being held.
/// produce(i) returns a T; consume takes a T&&. An exception from either ends the loop and
/// propagates (what was produced and not consumed is destroyed).
template <typename T, typename Produce, typename Consume>
void for_each_index_in_order(std::size_t n, Produce&& produce, Consume&& consume,
                             ExecutionPolicy policy = ExecutionPolicy::Par,
                             std::size_t window = 0) {
  if (policy == ExecutionPolicy::Seq || n <= 1) {
    for (std::size_t i = 0; i < n; ++i) consume(produce(i));
    return;
  }
  if (window == 0)
    window = std::max<std::size_t>(
        2, 4 * static_cast<std::size_t>(tbb::this_task_arena::max_concurrency()));
  // Tokens leave the last, in-order stage in index order, so when index i enters, i - window
  // has left and slot i % window is free.
  std::vector<std::optional<T>> slots(window);
  std::size_t next = 0;
  tbb::parallel_pipeline(
      window,
      tbb::make_filter<void, std::size_t>(tbb::filter_mode::serial_in_order,
                                          [&](tbb::flow_control& control) {
                                            if (next == n) {
                                              control.stop();
                                              return std::size_t{0};
                                            }
                                            return next++;
                                          }) &
          tbb::make_filter<std::size_t, std::size_t>(tbb::filter_mode::parallel,
                                                     [&](std::size_t i) {
                                                       slots[i % window].emplace(produce(i));
                                                       return i;
                                                     }) &
          tbb::make_filter<std::size_t, void>(tbb::filter_mode::serial_in_order,
                                              [&](std::size_t i) {
                                                std::optional<T>& slot = slots[i % window];
                                                T value = std::move(*slot);
                                                slot.reset();
                                                consume(std::move(value));
                                              }));
}

/// Limits the number of worker threads for its lifetime (0 = hardware default).
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);
  ~ThreadLimit();
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vgrade
