// ductile — two independent jobs at once on a persistent helper thread: passes through two
// networks (run_pair), or the two halves of one product or optimiser step (run_halves). Starting
// a std::thread per update cost tens of microseconds, a large share of an update of small
// networks; the helper spins briefly between jobs, then sleeps.
#pragma once

#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <utility>

namespace ductile {

/// Networks at least this large (hidden1 x hidden2 x batch) share an update between two cores;
/// smaller ones run on one, where handing work to another core costs more than it saves.
inline constexpr long long kParallelCriticWork = 1LL << 20;
/// A product of a parallel network (nn::MLP::set_parallel) at least this large (out x in x
/// batch multiply-adds, about 15 us on one core) is shared by the two cores: handing half of it
/// over costs about a microsecond.
inline constexpr long long kSplitProductWork = 1LL << 19;
/// A parameter tensor of a parallel optimiser (nn::Adam::set_parallel) at least this large is
/// updated half on each core.
inline constexpr long long kSplitTensorSize = 1LL << 14;

class PairRunner {
public:
  /// The process's helper, started on first use.
  static PairRunner& instance();
  /// Runs `second` on the helper and `first` on the caller; returns when both are done and
  /// rethrows an exception of either. False (nothing run) when another thread holds the helper.
  bool run(void (*first)(void*), void* first_ctx, void (*second)(void*), void* second_ctx);
  /// Jobs run on the helper so far (tests: that work was shared at all).
  long long jobs() const { return jobs_.load(std::memory_order_relaxed); }

private:
  PairRunner();
  void loop();
  std::mutex m_;
  std::condition_variable cv_;
  std::atomic<int> state_{0};  ///< 0 idle, 1 a job posted, 2 the job done
  std::atomic<bool> in_use_{false}, sleeping_{false};
  std::atomic<long long> jobs_{0};
  void (*fn_)(void*) = nullptr;
  void* ctx_ = nullptr;
  std::exception_ptr error_;
  std::thread thread_;
};

/// Runs two independent jobs, at once when `parallel` (`second` on the helper thread, or a new
/// thread if the helper is busy), else one after the other on the caller. Each job touches only
/// its own network, so the result does not depend on the choice or the scheduling.
/// Off: every pair runs on the caller, one job after the other (benchmarks measure one core).
inline std::atomic<bool> g_pairs_parallel{true};

template <class F1, class F2>
void run_pair(bool parallel, F1&& first, F2&& second) {
  if (!parallel || !g_pairs_parallel.load(std::memory_order_relaxed)) {
    first();
    second();
    return;
  }
  auto call1 = [](void* p) { (*static_cast<std::remove_reference_t<F1>*>(p))(); };
  auto call2 = [](void* p) { (*static_cast<std::remove_reference_t<F2>*>(p))(); };
  if (PairRunner::instance().run(call1, &first, call2, &second)) return;
  std::thread t(std::forward<F2>(second));
  first();
  t.join();
}

/// Runs the two halves of one computation, at once on the helper thread when it is free, else (inside
/// a pair, or with pairs switched off) one after the other on the caller. Each half writes its
/// own part of the result, so the result is the same either way.
template <class F1, class F2>
void run_halves(F1&& first, F2&& second) {
  auto call1 = [](void* p) { (*static_cast<std::remove_reference_t<F1>*>(p))(); };
  auto call2 = [](void* p) { (*static_cast<std::remove_reference_t<F2>*>(p))(); };
  void* p1 = const_cast<void*>(static_cast<const void*>(&first));
  void* p2 = const_cast<void*>(static_cast<const void*>(&second));
  if (g_pairs_parallel.load(std::memory_order_relaxed) && PairRunner::instance().run(call1, p1, call2, p2)) return;
  first();
  second();
}

}  // namespace ductile
