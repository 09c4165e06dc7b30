#include "common/process.h"

#include <dlfcn.h>
#include <malloc.h>

namespace glass {

void ConfigureProcess(int blas_threads) {
  // Looked up at run time: OpenBLAS is what the executables link for BLAS (CMake GLASS_OPENBLAS),
  // but the core library does not require it.
  using SetBlasThreads = void (*)(int);
  if (auto f = reinterpret_cast<SetBlasThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
    f(blas_threads > 0 ? blas_threads : 1);
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

}  // namespace glass
