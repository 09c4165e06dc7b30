// An in-process stand-in for an MPI job in tests: N threads, each with a Comm of its rank, the
// collectives implemented by one exchange of every rank's bytes (a generation barrier). It lets
// the library's multi-rank code (sharded training, the augment run's protocol) be tested for
// every rank count without mpirun; tests/test_cli_mpi.cpp runs the real thing.
#pragma once

#include <gtest/gtest.h>

#include <condition_variable>
#include <cstdlib>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "common/comm.h"

namespace glass::test {

class ThreadGroup {
 public:
  explicit ThreadGroup(int ranks) : n_(ranks), slots_(ranks) {
    for (int r = 0; r < ranks; ++r) comms_.emplace_back(new Member(this, r));
  }
  const Comm& comm(int rank) const { return *comms_[rank]; }
  // Runs body(rank) on one thread per rank and waits for all.
  void Run(const std::function<void(int rank)>& body) const {
    std::vector<std::thread> threads;
    for (int r = 0; r < n_; ++r) threads.emplace_back(body, r);
    for (std::thread& t : threads) t.join();
  }

 private:
  // Every rank's `mine`, in rank order, once all ranks have called it.
  std::vector<std::string> Exchange(int rank, const std::string& mine) {
    std::unique_lock<std::mutex> lock(mu_);
    slots_[rank] = mine;
    const int64_t generation = generation_;
    if (++arrived_ == n_) {
      result_ = slots_;
      arrived_ = 0;
      ++generation_;
      cv_.notify_all();
    } else {
      cv_.wait(lock, [&] { return generation_ != generation; });
    }
    return result_;
  }

  class Member : public Comm {
   public:
    Member(ThreadGroup* g, int rank) : g_(g), rank_(rank) {}
    int rank() const override { return rank_; }
    int size() const override { return g_->n_; }
    Status Broadcast(std::string* bytes) const override {
      *bytes = g_->Exchange(rank_, rank_ == 0 ? *bytes : std::string())[0];
      return Status::Ok();
    }
    Status Gather(const std::string& mine, std::vector<std::string>* all,
                  const std::function<double()>&) const override {
      std::vector<std::string> got = g_->Exchange(rank_, mine);
      if (rank_ == 0) *all = std::move(got);
      return Status::Ok();
    }
    Status AllGather(const std::string& mine, std::vector<std::string>* all) const override {
      *all = g_->Exchange(rank_, mine);
      return Status::Ok();
    }
    Status AllReduceSum(std::vector<int64_t>* v) const override { return Reduce(v, false); }
    Status AllReduceMax(std::vector<double>* v) const override { return Reduce(v, true); }
    [[noreturn]] void Abort(const std::string& message, int) const override {
      ADD_FAILURE() << "rank " << rank_ << " aborted: " << message;
      std::abort();
    }

   private:
    template <class T>
    Status Reduce(std::vector<T>* v, bool max) const {
      const std::string mine(reinterpret_cast<const char*>(v->data()), sizeof(T) * v->size());
      const std::vector<std::string> all = g_->Exchange(rank_, mine);
      std::vector<T> out(v->size(), T(0));
      for (size_t r = 0; r < all.size(); ++r) {
        EXPECT_EQ(all[r].size(), mine.size()) << "ranks reduce vectors of different lengths";
        const T* x = reinterpret_cast<const T*>(all[r].data());
        for (size_t i = 0; i < v->size(); ++i)
          out[i] = max ? (r == 0 ? x[i] : std::max(out[i], x[i])) : out[i] + x[i];
      }
      *v = std::move(out);
      return Status::Ok();
    }
    ThreadGroup* g_;
    int rank_;
  };

  int n_;
  std::mutex mu_;
  std::condition_variable cv_;
  int arrived_ = 0;
  int64_t generation_ = 0;
  std::vector<std::string> slots_, result_;
  std::vector<std::unique_ptr<Member>> comms_;
};

}  // namespace glass::test
