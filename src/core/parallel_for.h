// Independent jobs 0..count-1 on up to `threads` joined worker threads (the Monte Carlo
// drivers' trial pools). Jobs are claimed in index order; each job writes only its own
// output. The first exception a job throws is rethrown on the caller's thread after every
// worker has been joined (the remaining jobs are not started).
#pragma once

#include <functional>

namespace tdvio {

void ParallelFor(int count, int threads, const std::function<void(int)>& job);

}  // namespace tdvio
