#include "agents/pair_runner.hpp"

#include <chrono>

namespace ductile {

PairRunner& PairRunner::instance() {
  static PairRunner runner;
  return runner;
}

PairRunner::PairRunner() : thread_([this] { loop(); }) {}

PairRunner::~PairRunner() {
  {
    std::lock_guard<std::mutex> lock(m_);
    stop_ = true;
  }
  cv_.notify_one();
  thread_.join();
}

void PairRunner::loop() {
  using clock = std::chrono::steady_clock;
  for (;;) {
    // spin for up to 100 us after a job (an update's next critic job comes within that), then sleep
    const auto spin_until = clock::now() + std::chrono::microseconds(100);
    while (state_.load(std::memory_order_acquire) != 1 && !stop_.load() && clock::now() < spin_until) {
    }
    if (state_.load(std::memory_order_acquire) != 1) {
      std::unique_lock<std::mutex> lock(m_);
      sleeping_ = true;
      cv_.wait(lock, [&] { return state_.load(std::memory_order_acquire) == 1 || stop_.load(); });
      sleeping_ = false;
    }
    if (stop_.load() && state_.load() != 1) return;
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
  if (!in_use_.compare_exchange_strong(expected, true)) return false;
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
  const std::exception_ptr theirs = error_;
  in_use_.store(false);
  if (mine) std::rethrow_exception(mine);
  if (theirs) std::rethrow_exception(theirs);
  return true;
}

}  // namespace ductile
