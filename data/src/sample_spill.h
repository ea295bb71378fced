#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "palpa/core/servo_sample.h"
#include "palpa/data/session_store.h"

namespace palpa::data {

// Where the recorder puts samples the database refuses (a full disk) once its memory cap is
// reached: a file beside the database, "<database>.spill.<session>", merged into the session
// when the database takes writes again and then deleted. It knows nothing of the samples'
// columns: records are the ServoSample bytes as they are in memory, so a spill is read back
// only by a build with the same sample size (the header says which).
//
// Layout (native byte order):
//   header: "PALPASPL" (8 bytes), version u32, sizeof(ServoSample) u32, session i64
//   chunks: 'CHNK' u32, samples u32, events u32, payload bytes u32, FNV-1a 64 of the payload
//           u64; payload: the samples, then each event as t_us i64, kind bytes u32, detail
//           bytes u32, kind, detail.
// A chunk is complete or ignored: a process killed in the middle of a write leaves a short
// last chunk, which is not merged (those samples were in memory only). Chunks are merged one
// transaction each; a chunk whose last tick is already stored (a merge cut short after a
// commit) is skipped, so a merge can be repeated without duplicates.
//
// Ownership is an exclusive flock(2) on the open file, held for the life of the object: the
// kernel lets go when the process dies, which is how an open tells a live recorder's spill
// from one left behind.
class SampleSpill {
 public:
  static std::string pathFor(const std::string& dbPath, std::int64_t session);

  SampleSpill(const std::string& dbPath, std::int64_t session);  // no file until an append
  ~SampleSpill();                                                // the file stays if not empty
  SampleSpill(const SampleSpill&) = delete;
  SampleSpill& operator=(const SampleSpill&) = delete;

  const std::string& path() const noexcept { return m_path; }
  std::uint64_t samples() const noexcept { return m_samples; }  // in the file, not merged
  bool empty() const noexcept { return m_fd < 0; }

  // Appends the samples in chunks of at most `chunk` samples (the events with the last one),
  // then syncs the file once. Throws LoadError naming the spill file; on failure the file is
  // cut back to where it was, so it never holds a partial chunk that a merge would skip.
  void append(std::span<const core::ServoSample> samples, std::span<const SessionEvent> events,
              std::size_t chunk);

  // Writes what is not merged yet into the store, chunk by chunk in tick order, then deletes
  // the file. `buffer` holds one chunk's samples. Throws LoadError (the database's or the
  // spill's) with the chunks before the failing one committed; the next call goes on from
  // there. Adds the samples written to `written` as each chunk commits, a throw or not.
  void mergeInto(SessionStore& store, std::vector<core::ServoSample>& buffer,
                 std::uint64_t& written);

 private:
  void create();
  void remove() noexcept;

  std::string m_path;
  std::int64_t m_session;
  int m_fd = -1;
  std::uint64_t m_size = 0;    // bytes in the file
  std::uint64_t m_merged = 0;  // bytes already merged (the header's end at least)
  std::uint64_t m_samples = 0;
};

// Merges the spills beside the database that no live process holds (their recorder died, or
// stopped while the database still refused writes) and deletes them. A spill that cannot be
// merged now (the disk is still full, the session is gone, another build's sample size) stays
// for a later open; `error` then says why. Returns the samples merged.
std::uint64_t mergeLeftoverSpills(SessionStore& store, std::string& error) noexcept;

}  // namespace palpa::data
