#pragma once
// A job that runs on a second thread while its owner goes on for `lag` ticks (frames), and
// is joined at that fixed tick (or earlier, when the owner needs it), so that results
// depend on the lag but never on thread timing. With lag 0 the job runs on the owner's
// thread when it is joined.

#include <future>
#include <optional>
#include <utility>

namespace perch::tools {

template <class Result>
class LaggedJob {
 public:
  explicit LaggedJob(int lag) : lag_(lag) {}

  bool lagged() const { return lag_ > 0; }
  bool pending() const { return future_.valid(); }

  // Starts `job` (a callable returning Result); the previous job must have been joined.
  template <class Job>
  void Start(Job&& job) {
    ticks_ = 0;
    future_ =
        std::async(lagged() ? std::launch::async : std::launch::deferred, std::forward<Job>(job));
  }
  // Counts one tick of the owner; true when a pending job is due now.
  bool Tick() { return pending() && ticks_++ == lag_; }
  // Waits for the pending job (runs it, with lag 0) and returns its result.
  std::optional<Result> Join() {
    if (!pending()) return std::nullopt;
    return future_.get();
  }

 private:
  int lag_;
  int ticks_ = 0;
  std::future<Result> future_;
};

}  // namespace perch::tools
