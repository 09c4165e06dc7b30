// The MPI implementation of Comm (built when CMake finds MPI). Only the thread that called
// MpiSession::Start makes MPI calls (MPI_THREAD_FUNNELED): worker threads compute, never talk.
#include <mpi.h>

#include <chrono>
#include <climits>
#include <cstdio>
#include <thread>

#include "common/comm.h"

namespace glass {

namespace {

class MpiComm : public Comm {
 public:
  MpiComm(MPI_Comm comm, double timeout) : comm_(comm), timeout_(timeout) {
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void set_timeout(double t) { timeout_ = t; }

  Status Broadcast(std::string* bytes) const override {
    uint64_t n = bytes->size();
    MPI_Request r;
    MPI_Ibcast(&n, 1, MPI_UINT64_T, 0, comm_, &r);
    Wait(&r, "broadcast");
    GLASS_RETURN_IF_ERROR(CheckCount(n, "broadcast"));
    if (rank_ != 0) bytes->resize(n);
    if (n == 0) return Status::Ok();
    MPI_Ibcast(bytes->data(), static_cast<int>(n), MPI_BYTE, 0, comm_, &r);
    Wait(&r, "broadcast");
    return Status::Ok();
  }

  Status Gather(const std::string& mine, std::vector<std::string>* all,
                const std::function<double()>& idle) const override {
    return Collect(mine, all, false, idle);
  }
  Status AllGather(const std::string& mine, std::vector<std::string>* all) const override {
    return Collect(mine, all, true, nullptr);
  }

  Status AllReduceSum(std::vector<int64_t>* v) const override {
    GLASS_RETURN_IF_ERROR(CheckCount(v->size(), "sum"));
    MPI_Request r;
    MPI_Iallreduce(MPI_IN_PLACE, v->data(), static_cast<int>(v->size()), MPI_INT64_T, MPI_SUM,
                   comm_, &r);
    Wait(&r, "sum");
    return Status::Ok();
  }
  Status AllReduceMax(std::vector<double>* v) const override {
    GLASS_RETURN_IF_ERROR(CheckCount(v->size(), "max"));
    MPI_Request r;
    MPI_Iallreduce(MPI_IN_PLACE, v->data(), static_cast<int>(v->size()), MPI_DOUBLE, MPI_MAX, comm_,
                   &r);
    Wait(&r, "max");
    return Status::Ok();
  }

  [[noreturn]] void Abort(const std::string& message, int code) const override {
    std::fprintf(stderr, "glass (rank %d of %d): %s\n", rank_, size_, message.c_str());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);  // MPI_Abort does not return; in case an implementation does
  }

 private:
  // Polls r until it completes; no completion within the timeout ends the job: a peer died
  // (Open MPI's launcher usually ends the job itself then) or hangs.
  void Wait(MPI_Request* r, const char* what, const std::function<double()>& idle = nullptr) const {
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    auto pause = std::chrono::microseconds(0);
    for (int done = 0;;) {
      MPI_Test(r, &done, MPI_STATUS_IGNORE);
      if (done) return;
      const double waited = std::chrono::duration<double>(Clock::now() - start).count();
      if (timeout_ > 0 && waited > timeout_ && (!idle || idle() > timeout_)) {
        char line[256];
        std::snprintf(line, sizeof line,
                      "no progress in a collective %s for %.0f s (--mpi-timeout): a rank died or "
                      "hangs; the job stops, the run folder is consistent, --resume continues",
                      what, waited);
        Abort(line, 1);
      }
      // Spin first (a training step's exchanges take microseconds), then back off to 1 ms.
      if (pause.count() > 0) std::this_thread::sleep_for(pause);
      pause = std::min(std::chrono::microseconds(1000), pause + std::chrono::microseconds(20));
    }
  }

  static Status CheckCount(uint64_t n, const char* what) {
    if (n > static_cast<uint64_t>(INT_MAX))
      return InvalidArgument(std::string("MPI ") + what + " of " + std::to_string(n) +
                             " elements: more than one message can carry (2^31 - 1)");
    return Status::Ok();
  }

  Status Collect(const std::string& mine, std::vector<std::string>* all, bool everyone,
                 const std::function<double()>& idle) const {
    GLASS_RETURN_IF_ERROR(CheckCount(mine.size(), "gather"));
    const int n = static_cast<int>(mine.size());
    std::vector<int> counts(size_), offsets(size_);
    MPI_Request r;
    if (everyone)
      MPI_Iallgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_, &r);
    else
      MPI_Igather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_, &r);
    Wait(&r, "gather", idle);
    const bool receives = everyone || rank_ == 0;
    uint64_t total = 0;
    if (receives)
      for (int k = 0; k < size_; ++k) {
        offsets[k] = static_cast<int>(std::min<uint64_t>(total, INT_MAX));
        total += static_cast<uint64_t>(counts[k]);
      }
    // A total past one message's reach: every rank of an all-gather sees it and returns the
    // error; a gather's root alone knows it and cannot leave its peers waiting.
    if (total > static_cast<uint64_t>(INT_MAX)) {
      if (everyone) return CheckCount(total, "gather");
      Abort("gathered messages of " + std::to_string(total) + " bytes exceed 2^31 - 1", 1);
    }
    std::string buffer(receives ? total : 0, '\0');
    if (everyone)
      MPI_Iallgatherv(mine.data(), n, MPI_BYTE, buffer.data(), counts.data(), offsets.data(),
                      MPI_BYTE, comm_, &r);
    else
      MPI_Igatherv(mine.data(), n, MPI_BYTE, buffer.data(), counts.data(), offsets.data(), MPI_BYTE,
                   0, comm_, &r);
    Wait(&r, "gather", idle);
    if (!receives) return Status::Ok();
    all->assign(size_, std::string());
    for (int k = 0; k < size_; ++k) (*all)[k] = buffer.substr(offsets[k], counts[k]);
    return Status::Ok();
  }

  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  double timeout_;
};

}  // namespace

bool MpiAvailable() { return true; }

Result<std::unique_ptr<MpiSession>> MpiSession::Start(int* argc, char*** argv,
                                                      double timeout_seconds) {
  int provided = 0;
  if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
    return Status(StatusCode::kIoError, "MPI_Init_thread failed");
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    return Status(StatusCode::kIoError, "this MPI does not support MPI_THREAD_FUNNELED");
  }
  std::unique_ptr<MpiSession> s(new MpiSession());
  s->world_ = std::make_unique<MpiComm>(MPI_COMM_WORLD, timeout_seconds);
  return s;
}

MpiSession::~MpiSession() { MPI_Finalize(); }

void MpiSession::set_timeout(double seconds) {
  static_cast<MpiComm&>(*world_).set_timeout(seconds);
}

}  // namespace glass
