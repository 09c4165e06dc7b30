// Process-wide settings that only an application's main should make (the glass CLI, the
// benchmarks and the tests do); library calls never change them.
#pragma once

namespace glass {

// OpenBLAS on `blas_threads` threads (0 = one: a training step's GEMMs then do not depend on the
// thread count, and its pool does not spin against OpenMP's; see vae/parallel_linear.h), and glibc
// kept from unmapping large freed blocks (each gradient or Adam temporary would pay its page
// faults again: measured Adam step 70 ms → 11 ms at N = 1000).
void ConfigureProcess(int blas_threads = 0);

}  // namespace glass
