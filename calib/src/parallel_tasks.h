// SPDX-License-Identifier: MIT
// Independent tasks 0 .. count - 1 on up to num_threads threads, the caller's among them: each
// free thread takes the next task. Used for the per-output-group work of the GPs (a
// factorisation or a hyperparameter fit per group), where every task writes only its own
// result and BLAS runs single-threaded (dense_cholesky.cc), so the results do not depend on
// the thread count. An exception thrown by a task is rethrown on the caller's thread once
// every thread has joined (the lowest-numbered task's, if several threw).
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>
#include <vector>

namespace twincal::calib::internal {

template <typename Task>
void ForEachTask(int count, int num_threads, const Task& task) {
  std::atomic<int> next{0};
  std::vector<std::exception_ptr> errors(static_cast<size_t>(std::max(count, 0)));
  auto work = [&] {
    for (int i = next.fetch_add(1); i < count; i = next.fetch_add(1)) {
      try {
        task(i);
      } catch (...) {
        errors[static_cast<size_t>(i)] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(num_threads, count); ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace twincal::calib::internal
