#include "common/comm.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <thread>

namespace glass {

namespace {

class Self : public Comm {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  Status Broadcast(std::string*) const override { return Status::Ok(); }
  Status Gather(const std::string& mine, std::vector<std::string>* all,
                const std::function<double()>&) const override {
    *all = {mine};
    return Status::Ok();
  }
  Status AllGather(const std::string& mine, std::vector<std::string>* all) const override {
    *all = {mine};
    return Status::Ok();
  }
  Status AllReduceSum(std::vector<int64_t>*) const override { return Status::Ok(); }
  Status AllReduceMax(std::vector<double>*) const override { return Status::Ok(); }
  [[noreturn]] void Abort(const std::string& message, int code) const override {
    std::fprintf(stderr, "glass: %s\n", message.c_str());
    std::exit(code);
  }
};

}  // namespace

const Comm& SelfComm() {
  static const Self self;
  return self;
}

bool LaunchedByMpi() {
  // Open MPI's mpirun, MPICH/Hydra and Slurm's PMI-2, PMIx (Open MPI 4 and srun --mpi=pmix).
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

int CoresPerRank() {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  for (const char* v : {"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS", "SLURM_NTASKS_PER_NODE"})
    if (const char* s = std::getenv(v)) {
      const int n = std::atoi(s);
      if (n > 0) return std::max(1, cores / n);
    }
  return cores;
}

#ifndef GLASS_HAVE_MPI
bool MpiAvailable() { return false; }

Result<std::unique_ptr<MpiSession>> MpiSession::Start(int*, char***, double) {
  return Status(StatusCode::kInvalidArgument,
                "this glass was built without MPI (install libopenmpi-dev and rebuild: "
                "scripts/install-deps.sh, scripts/build.sh)");
}
MpiSession::~MpiSession() = default;
void MpiSession::set_timeout(double) {}
#endif

}  // namespace glass
