// core/parallel.hpp: run_both's concurrency and error order, and for_each_index_in_order's order.
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "core/parallel.hpp"

using namespace vgrade;

namespace {

/// Waits up to `seconds` for `flag`; true if it was set.
bool wait_for(const std::atomic<bool>& flag, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!flag.load()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::yield();
  }
  return true;
}

}  // namespace

TEST_CASE("run_both runs its two calls at once on the pool", "[core][parallel]") {
  if (tbb::this_task_arena::max_concurrency() < 2) return;  // one thread cannot overlap
  std::atomic<bool> a_started{false}, b_started{false};
  bool a_saw_b = false, b_saw_a = false;
  run_both([&] { a_started = true; a_saw_b = wait_for(b_started, 30.0); },
           [&] { b_started = true; b_saw_a = wait_for(a_started, 30.0); });
  // Each waited for the other to begin: run one after the other, the first would time out.
  CHECK(a_saw_b);
  CHECK(b_saw_a);
}

TEST_CASE("run_both reports the first call's error whatever the timing", "[core][parallel]") {
  for (const ExecutionPolicy policy : {ExecutionPolicy::Par, ExecutionPolicy::Seq}) {
    INFO("policy " << (policy == ExecutionPolicy::Par ? "par" : "seq"));
    std::atomic<bool> b_done{false};
    // b fails at once, a later: a's error is the one that surfaces.
    const auto both_fail = [&] {
      run_both(
          [] {
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
            throw std::runtime_error("a");
          },
          [&] {
            b_done = true;
            throw std::logic_error("b");
          },
          policy);
    };
    CHECK_THROWS_WITH(both_fail(), "a");
    // Seq skips b once a failed; Par runs both to their end.
    CHECK(b_done.load() == (policy == ExecutionPolicy::Par));

    bool a_done = false;
    CHECK_THROWS_WITH(run_both([&] { a_done = true; }, [] { throw std::logic_error("b"); }, policy),
                      "b");
    CHECK(a_done);

    int sum = 0;
    run_both([&] { sum += 1; }, [&] { sum += 2; }, ExecutionPolicy::Seq);
    CHECK(sum == 3);
  }
}

TEST_CASE("for_each_index_in_order consumes every index once, in order", "[core][parallel]") {
  for (const std::size_t window : {std::size_t{0}, std::size_t{2}, std::size_t{7}}) {
    INFO("window " << window);
    std::vector<std::size_t> consumed;
    for_each_index_in_order<std::string>(
        1000, [](std::size_t i) { return std::to_string(i * i); },
        [&](std::string&& s) { consumed.push_back(std::stoul(s)); }, ExecutionPolicy::Par,
        window);
    REQUIRE(consumed.size() == 1000);
    for (std::size_t i = 0; i < consumed.size(); ++i) REQUIRE(consumed[i] == i * i);
  }
  // An exception in produce ends the loop and propagates; nothing past it is consumed in order.
  std::vector<std::size_t> seen;
  CHECK_THROWS_WITH(for_each_index_in_order<std::size_t>(
                        500,
                        [](std::size_t i) {
                          if (i == 300) throw std::runtime_error("produce 300");
                          return i;
                        },
                        [&](std::size_t&& i) { seen.push_back(i); }),
                    "produce 300");
  REQUIRE(seen.size() <= 300);
  for (std::size_t i = 0; i < seen.size(); ++i) CHECK(seen[i] == i);
}
