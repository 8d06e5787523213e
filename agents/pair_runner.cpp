#include "agents/pair_runner.hpp"

#include <pthread.h>

#include <chrono>

namespace ductile {

namespace {
// a child forked after the helper started has no helper thread: it runs pairs on new threads
std::atomic<bool> forked_child{false};
}  // namespace

PairRunner& PairRunner::instance() {
  // never destroyed: the helper sleeps or spins on the object's own fields until the process
  // ends, and nothing is left to join at exit (or in a forked child, where the thread is gone)
  static PairRunner* runner = new PairRunner;
  return *runner;
}

PairRunner::PairRunner() : thread_([this] { loop(); }) {
  static const int registered = ::pthread_atfork(nullptr, nullptr, [] { forked_child = true; });
  (void)registered;
}

void PairRunner::loop() {
  using clock = std::chrono::steady_clock;
  for (;;) {
    // spin for up to 100 us after a job (an update's next critic job comes within that), then sleep
    const auto spin_until = clock::now() + std::chrono::microseconds(100);
    while (state_.load(std::memory_order_acquire) != 1 && clock::now() < spin_until) {
    }
    if (state_.load(std::memory_order_acquire) != 1) {
      std::unique_lock<std::mutex> lock(m_);
      sleeping_ = true;
      cv_.wait(lock, [&] { return state_.load(std::memory_order_acquire) == 1; });
      sleeping_ = false;
    }
    try {
      fn_(ctx_);
    } catch (...) {
      error_ = std::current_exception();
    }
    state_.store(2, std::memory_order_release);
  }
}

bool PairRunner::run(void (*first)(void*), void* first_ctx, void (*second)(void*), void* second_ctx) {
  bool expected = false;
  if (forked_child.load() || !in_use_.compare_exchange_strong(expected, true)) return false;
  fn_ = second;
  ctx_ = second_ctx;
  error_ = nullptr;
  {
    std::lock_guard<std::mutex> lock(m_);  // orders the post against a worker going to sleep
    state_.store(1, std::memory_order_release);
  }
  if (sleeping_.load()) cv_.notify_one();
  std::exception_ptr mine;
  try {
    first(first_ctx);
  } catch (...) {
    mine = std::current_exception();
  }
  for (int spins = 0; state_.load(std::memory_order_acquire) != 2; ++spins)
    if (spins > 1000) std::this_thread::yield();
  state_.store(0, std::memory_order_relaxed);
  jobs_.fetch_add(1, std::memory_order_relaxed);
  const std::exception_ptr theirs = error_;
  in_use_.store(false);
  if (mine) std::rethrow_exception(mine);
  if (theirs) std::rethrow_exception(theirs);
  return true;
}

}  // namespace ductile
