// Communication between the processes of one job (MPI ranks, issue 18) behind a small interface,
// so that no MPI type reaches a header and every caller also runs as a single process.
//
// Every collective is called by every rank of the job in the same order. None waits forever: the
// MPI implementation polls its non-blocking operation and, when no rank has made progress for
// `timeout_seconds`, ends the whole job (MPI_Abort) with a message naming the operation and the
// rank that noticed it. A run folder is consistent at every moment (atomic files, shape before
// manifest line), so ending the job loses at most the work in progress; `--resume` continues.
#pragma once

#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "common/status.h"

namespace glass {

class Comm {
 public:
  virtual ~Comm() = default;
  virtual int rank() const = 0;  // 0 … size()−1; rank 0 owns the output folder
  virtual int size() const = 0;
  bool is_root() const { return rank() == 0; }

  // *bytes: rank 0's value on entry; every rank's on return.
  virtual Status Broadcast(std::string* bytes) const = 0;
  // Rank 0 receives every rank's `mine` in rank order in *all (others: *all untouched).
  // idle_seconds (optional) says how long ago the job last showed progress by other means (e.g.
  // log files): the timeout then ends the job only when that, too, exceeds it — for a gather
  // that legitimately waits for long independent work.
  virtual Status Gather(const std::string& mine, std::vector<std::string>* all,
                        const std::function<double()>& idle_seconds = nullptr) const = 0;
  // Every rank receives every rank's `mine` in rank order.
  virtual Status AllGather(const std::string& mine, std::vector<std::string>* all) const = 0;
  // Element-wise sums (exact and independent of the order: integers) and maxima, in place; every
  // rank passes vectors of one length.
  virtual Status AllReduceSum(std::vector<int64_t>* values) const = 0;
  virtual Status AllReduceMax(std::vector<double>* values) const = 0;
  // Ends every process of the job with `code` after printing `message` (prefixed with the rank)
  // on stderr: for a rank that can no longer follow the collective protocol (its peers would
  // otherwise wait for it until their timeout).
  [[noreturn]] virtual void Abort(const std::string& message, int code) const = 0;
};

// The single process: rank 0 of 1; collectives copy their input.
const Comm& SelfComm();

// True when this build has the MPI path (CMake found MPI: Debian's libopenmpi-dev).
bool MpiAvailable();

// True when the process was started by an MPI launcher (mpirun, mpiexec, srun with PMI/PMIx):
// the launcher's environment variables are set.
bool LaunchedByMpi();

// Hardware threads for this process: all of them, divided among the ranks of the job that share
// this node (the launcher's local-size variable; 1 rank when none is set). At least 1.
int CoresPerRank();

// MPI for one process's life (main's to own: MPI_Init_thread, funneled, and MPI_Finalize).
class MpiSession {
 public:
  // Initialises MPI; an error when this build has no MPI path or initialisation fails.
  // timeout_seconds: the longest any collective of world() waits without progress.
  static Result<std::unique_ptr<MpiSession>> Start(int* argc, char*** argv, double timeout_seconds);
  ~MpiSession();  // MPI_Finalize
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  const Comm& world() const { return *world_; }
  void set_timeout(double seconds);

 private:
  MpiSession() = default;
  std::unique_ptr<Comm> world_;
};

// Appends and reads fixed-layout binary values (native byte order: the ranks of one job share
// one architecture) for the messages the ranks exchange.
class ByteWriter {
 public:
  template <class T>
  void Put(const T& v) {
    static_assert(std::is_trivially_copyable<T>::value, "plain values only");
    bytes_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void PutBytes(const void* data, size_t n) {
    Put<uint64_t>(n);
    bytes_.append(static_cast<const char*>(data), n);
  }
  void PutString(const std::string& s) { PutBytes(s.data(), s.size()); }
  // An Eigen matrix: its size and its coefficients in storage order, bit for bit.
  template <class M>
  void PutMatrix(const M& m) {
    Put<int64_t>(m.rows());
    Put<int64_t>(m.cols());
    PutBytes(m.data(), sizeof(typename M::Scalar) * static_cast<size_t>(m.size()));
  }
  // A Status: its code and message.
  void PutStatus(const Status& s) {
    Put<int32_t>(static_cast<int32_t>(s.code()));
    PutString(s.message());
  }
  const std::string& bytes() const { return bytes_; }
  std::string Take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
  template <class T>
  bool Get(T* v) {
    static_assert(std::is_trivially_copyable<T>::value, "plain values only");
    if (bytes_.size() - pos_ < sizeof(T)) return false;
    std::memcpy(v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  // n bytes announced by PutBytes into out (resized); false when fewer remain.
  bool GetBytes(std::string* out) {
    uint64_t n = 0;
    if (!Get(&n) || bytes_.size() - pos_ < n) return false;
    out->assign(bytes_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  // A matrix written by PutMatrix into *m (resized); false when short, or when its size does
  // not match the bytes or M's fixed dimensions.
  template <class M>
  bool GetMatrix(M* m) {
    int64_t rows = 0, cols = 0;
    std::string data;
    if (!Get(&rows) || !Get(&cols) || !GetBytes(&data) || rows < 0 || cols < 0) return false;
    if ((M::RowsAtCompileTime >= 0 && rows != M::RowsAtCompileTime) ||
        (M::ColsAtCompileTime >= 0 && cols != M::ColsAtCompileTime))
      return false;
    if (data.size() != sizeof(typename M::Scalar) * static_cast<uint64_t>(rows * cols))
      return false;
    m->resize(rows, cols);
    std::memcpy(m->data(), data.data(), data.size());
    return true;
  }
  // A Status written by PutStatus; false when short or its code is not a StatusCode.
  bool GetStatus(Status* s) {
    int32_t code = 0;
    std::string message;
    if (!Get(&code) || !GetBytes(&message) || code < 0 ||
        code > static_cast<int32_t>(StatusCode::kHelp))
      return false;
    *s = code == 0 ? Status::Ok() : Status(static_cast<StatusCode>(code), message);
    return true;
  }
  bool done() const { return pos_ == bytes_.size(); }

 private:
  const std::string& bytes_;
  size_t pos_ = 0;
};

}  // namespace glass
