#pragma once

// Reading a session's samples on one thread while another sends them: over one connection,
// reading the station's SQLite and the server's storing took turns.
#include <cstddef>

#include "palpa/centre/session_upload.h"

namespace palpa::centre {

// Runs `read` on a thread of its own, copying its pieces into a ring of `depth` (> 0) slots,
// and calls `take` on the calling thread with each piece, in order, as `read` gave it. An
// exception from either ends both: `read`'s is rethrown here once `take` has had every piece
// before it; `take`'s stops `read` at its next piece and is rethrown once the thread is
// joined. Returns when `read` has returned and `take` has had every piece.
void readAhead(const SampleFeed& read, std::size_t depth, const SampleTake& take);

}  // namespace palpa::centre
