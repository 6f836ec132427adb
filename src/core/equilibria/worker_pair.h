// Internal to the core (not installed): the calling thread and one helper thread sharing batches of independent jobs
// (the search's Newton runs, clamped_search.cpp). The helper lives as long as the WorkerPair; each run() hands it
// the batch and returns when every job of it is done. Which thread runs which job is not fixed, so a job must write
// only its own outputs: the results are then the same as a serial run's, whatever the scheduling.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>

namespace helix_rod::core {
namespace detail {

class WorkerPair {
 public:
  /// @p helper false: no helper thread, run() runs every job on the calling thread (the same results).
  explicit WorkerPair(bool helper = true) {
    if (helper) helper_ = std::thread([this] { loop(); });
  }
  ~WorkerPair() {
    if (!helper_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    helper_.join();
  }
  WorkerPair(const WorkerPair&) = delete;
  WorkerPair& operator=(const WorkerPair&) = delete;

  /// job(i) for i in [0, n), each once, on this thread and the helper; returns when all are done.
  void run(std::size_t n, const std::function<void(std::size_t)>& job) {
    if (!helper_.joinable() || n <= 1) {
      for (std::size_t i = 0; i < n; ++i) job(i);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = &job;
      n_ = n;
      next_ = 0;
      done_ = 0;
      open_ = true;
      ++generation_;
    }
    wake_.notify_one();
    work();
    std::unique_lock<std::mutex> lock(mutex_);
    open_ = false;  // a helper that has not joined this batch by now does not (its jobs are done)
    finished_.wait(lock, [&] { return done_ == n_ && !helper_in_; });
  }

 private:
  void work() {
    std::size_t mine = 0;
    for (std::size_t i = next_++; i < n_; i = next_++) {
      (*job_)(i);
      ++mine;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    done_ += mine;
  }
  void loop() {
    unsigned long seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        if (!open_) continue;
        helper_in_ = true;  // job_ and n_ stay as they are until it leaves
      }
      work();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        helper_in_ = false;
      }
      finished_.notify_one();
    }
  }

  std::thread helper_;
  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  const std::function<void(std::size_t)>* job_ = nullptr;
  std::size_t n_ = 0;
  std::atomic<std::size_t> next_{0};
  std::size_t done_ = 0;
  unsigned long generation_ = 0;
  bool open_ = false, helper_in_ = false, stop_ = false;
};

}  // namespace detail
}  // namespace helix_rod::core
