#include "sample_spill.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <exception>
#include <filesystem>
#include <optional>
#include <type_traits>

#include "palpa/core/load_error.h"
#include "palpa/data/sample_fields.h"

namespace palpa::data {
namespace {

static_assert(std::is_trivially_copyable_v<core::ServoSample>,
              "the spill writes samples as their bytes");

constexpr char kMagic[8] = {'P', 'A', 'L', 'P', 'A', 'S', 'P', 'L'};
constexpr std::uint32_t kVersion = 2;
constexpr std::uint32_t kChunkMagic = 0x4b4e4843;  // "CHNK" in little-endian bytes

struct FileHeader {
  char magic[8];
  std::uint32_t version;
  std::uint32_t sampleSize;
  std::int64_t session;
  std::uint64_t layout;  // sampleLayout(): a spill of another build's samples is refused
};

struct ChunkHeader {
  std::uint32_t magic;
  std::uint32_t samples;
  std::uint32_t events;
  std::uint32_t payloadBytes;
  std::uint64_t checksum;  // FNV-1a 64 of the payload
};

// FNV-1a, 64 bits: enough to tell a chunk a power cut left half written from a whole one.
std::uint64_t fnv1a(const char* bytes, std::size_t n,
                    std::uint64_t hash = 14695981039346656037ull) {
  for (std::size_t k = 0; k < n; ++k) {
    hash ^= static_cast<unsigned char>(bytes[k]);
    hash *= 1099511628211ull;
  }
  return hash;
}

// Each described field's offset and size in ServoSample, hashed: a field added into padding
// leaves sizeof unchanged but changes this, so the bytes of another build are never misread.
std::uint64_t sampleLayout() noexcept {
  static const std::uint64_t layout = [] {
    const core::ServoSample s{};
    const char* base = reinterpret_cast<const char*>(&s);
    std::uint64_t hash = fnv1a(nullptr, 0);
    auto add = [&](const void* member, std::size_t size) {
      const std::uint64_t entry[2] = {
          static_cast<std::uint64_t>(static_cast<const char*>(member) - base), size};
      hash = fnv1a(reinterpret_cast<const char*>(entry), sizeof entry, hash);
    };
#define PALPA_SAMPLE_LAYOUT(column, unit, kind, member, since) add(&s.member, sizeof(s.member));
    PALPA_SAMPLE_FIELDS(PALPA_SAMPLE_LAYOUT)
#undef PALPA_SAMPLE_LAYOUT
    return hash;
  }();
  return layout;
}

[[noreturn]] void failErrno(const std::string& path, const std::string& what) {
  throw LoadError(path, 0, what + ": " + std::strerror(errno));
}

void writeAll(int fd, const std::string& path, const char* bytes, std::size_t n,
              std::uint64_t offset) {
  while (n > 0) {
    const ssize_t done = pwrite(fd, bytes, n, static_cast<off_t>(offset));
    if (done < 0 && errno == EINTR) continue;
    if (done <= 0) failErrno(path, "cannot write the spill file");
    bytes += done;
    n -= static_cast<std::size_t>(done);
    offset += static_cast<std::uint64_t>(done);
  }
}

// False at the end of the file (a short read is the end too: an incomplete last chunk).
bool readAll(int fd, const std::string& path, char* bytes, std::size_t n, std::uint64_t offset) {
  while (n > 0) {
    const ssize_t done = pread(fd, bytes, n, static_cast<off_t>(offset));
    if (done < 0 && errno == EINTR) continue;
    if (done < 0) failErrno(path, "cannot read the spill file");
    if (done == 0) return false;
    bytes += done;
    n -= static_cast<std::size_t>(done);
    offset += static_cast<std::uint64_t>(done);
  }
  return true;
}

template <typename T>
void appendBytes(std::string& out, const T& value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

template <typename T>
T takeBytes(const std::string& in, std::size_t& at, const std::string& path) {
  T value;
  if (at + sizeof value > in.size()) throw LoadError(path, 0, "a spilled event is cut short");
  std::memcpy(&value, in.data() + at, sizeof value);
  at += sizeof value;
  return value;
}

std::string takeText(const std::string& in, std::size_t& at, std::uint32_t n,
                     const std::string& path) {
  if (at + n > in.size()) throw LoadError(path, 0, "a spilled event is cut short");
  std::string text = in.substr(at, n);
  at += n;
  return text;
}

// The file's chunks from `offset` up to byte `end` into `session`, one transaction each;
// `offset` and `passed` (samples) follow what is committed, so a throw leaves them at the
// failing chunk. A chunk reaching past `end` or the file's end is incomplete and ends the
// merge. Adds the samples written to `written` as each chunk commits, so that a throw leaves it
// counting what did (a chunk stored before is passed, not written).
void mergeChunks(int fd, const std::string& path, std::int64_t session, std::uint64_t& offset,
                 std::uint64_t end, std::uint64_t& passed, std::uint64_t& written,
                 SessionStore& store, std::vector<core::ServoSample>& buffer) {
  const std::optional<std::uint64_t> stored = store.lastTick(session);
  std::string payload;
  std::vector<SessionEvent> events;
  for (;;) {
    ChunkHeader chunk{};
    if (offset + sizeof chunk > end) break;
    if (!readAll(fd, path, reinterpret_cast<char*>(&chunk), sizeof chunk, offset)) break;
    if (chunk.magic != kChunkMagic) {
      throw LoadError(path, 0, "no chunk at byte " + std::to_string(offset));
    }
    if (offset + sizeof chunk + chunk.payloadBytes > end) break;
    payload.resize(chunk.payloadBytes);
    if (!readAll(fd, path, payload.data(), payload.size(), offset + sizeof chunk)) break;
    if (fnv1a(payload.data(), payload.size()) != chunk.checksum) {
      throw LoadError(path, 0, "the chunk at byte " + std::to_string(offset) + " is damaged");
    }
    const std::size_t sampleBytes = std::size_t{chunk.samples} * sizeof(core::ServoSample);
    if (sampleBytes > payload.size()) {
      throw LoadError(path, 0, "the chunk at byte " + std::to_string(offset) + " is cut short");
    }
    if (buffer.size() < chunk.samples) buffer.resize(chunk.samples);
    std::memcpy(static_cast<void*>(buffer.data()), payload.data(), sampleBytes);
    std::size_t at = sampleBytes;
    events.clear();
    for (std::uint32_t k = 0; k < chunk.events; ++k) {
      SessionEvent e;
      e.t_us = takeBytes<std::int64_t>(payload, at, path);
      const std::uint32_t kindBytes = takeBytes<std::uint32_t>(payload, at, path);
      const std::uint32_t detailBytes = takeBytes<std::uint32_t>(payload, at, path);
      e.kind = takeText(payload, at, kindBytes, path);
      e.detail = takeText(payload, at, detailBytes, path);
      events.push_back(std::move(e));
    }
    // A chunk is committed whole, so its last tick tells whether an earlier merge stored it.
    const bool merged = chunk.samples > 0 && stored && buffer[chunk.samples - 1].tick <= *stored;
    if (!merged) {
      store.appendBatch(session, std::span(buffer.data(), chunk.samples), events);
      written += chunk.samples;
    }
    offset += sizeof chunk + payload.size();
    passed += chunk.samples;
  }
}

}  // namespace

std::string SampleSpill::pathFor(const std::string& dbPath, std::int64_t session) {
  return dbPath + ".spill." + std::to_string(session);
}

SampleSpill::SampleSpill(const std::string& dbPath, std::int64_t session)
    : m_path(pathFor(dbPath, session)), m_session(session) {}

SampleSpill::~SampleSpill() {
  if (m_fd >= 0) close(m_fd);  // releases the lock: the next open of the database merges it
}

void SampleSpill::create() {
  // Written under another name and renamed once locked and headed, so that an open looking
  // for leftovers never takes a spill that is being created.
  const std::string fresh = m_path + ".new";
  const int fd = open(fresh.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) failErrno(fresh, "cannot create the spill file");
  try {
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) failErrno(fresh, "cannot lock the spill file");
    FileHeader header{};
    std::memcpy(header.magic, kMagic, sizeof kMagic);
    header.version = kVersion;
    header.sampleSize = sizeof(core::ServoSample);
    header.session = m_session;
    header.layout = sampleLayout();
    writeAll(fd, fresh, reinterpret_cast<const char*>(&header), sizeof header, 0);
    if (fdatasync(fd) != 0) failErrno(fresh, "cannot sync the spill file");
    if (std::rename(fresh.c_str(), m_path.c_str()) != 0) {
      failErrno(m_path, "cannot rename " + fresh + " to the spill file");
    }
  } catch (...) {
    close(fd);
    unlink(fresh.c_str());
    throw;
  }
  // The rename itself survives a power cut once the folder is synced.
  const std::string folder = std::filesystem::path(m_path).parent_path().string();
  const int dir = open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    fsync(dir);
    close(dir);
  }
  m_fd = fd;
  m_size = sizeof(FileHeader);
  m_merged = m_size;
  m_samples = 0;
}

void SampleSpill::remove() noexcept {
  unlink(m_path.c_str());  // before the lock goes, so nobody takes the merged file again
  close(m_fd);
  m_fd = -1;
  m_size = m_merged = m_samples = 0;
}

void SampleSpill::append(std::span<const core::ServoSample> samples,
                         std::span<const SessionEvent> events, std::size_t chunk) {
  if (samples.empty() && events.empty()) return;
  if (m_fd < 0) create();
  if (chunk == 0) chunk = 1;
  std::uint64_t end = m_size;
  try {
    std::string bytes;
    std::size_t first = 0;
    do {
      const std::size_t n = std::min(chunk, samples.size() - first);
      const bool last = first + n == samples.size();
      std::string payload(reinterpret_cast<const char*>(samples.data() + first),
                          n * sizeof(core::ServoSample));
      if (last) {
        for (const SessionEvent& e : events) {
          appendBytes(payload, e.t_us);
          appendBytes(payload, static_cast<std::uint32_t>(e.kind.size()));
          appendBytes(payload, static_cast<std::uint32_t>(e.detail.size()));
          payload += e.kind;
          payload += e.detail;
        }
      }
      const ChunkHeader header{kChunkMagic, static_cast<std::uint32_t>(n),
                               last ? static_cast<std::uint32_t>(events.size()) : 0u,
                               static_cast<std::uint32_t>(payload.size()),
                               fnv1a(payload.data(), payload.size())};
      bytes.clear();
      appendBytes(bytes, header);
      bytes += payload;
      writeAll(m_fd, m_path, bytes.data(), bytes.size(), end);
      end += bytes.size();
      first += n;
    } while (first < samples.size());
    // One sync for the whole batch: once it returns, the samples survive a crash.
    if (fdatasync(m_fd) != 0) failErrno(m_path, "cannot sync the spill file");
  } catch (...) {
    // Should the cut fail too, what lies past m_size is never read: merges stop at m_size,
    // and the next append writes over it.
    const int cut = ftruncate(m_fd, static_cast<off_t>(m_size));
    static_cast<void>(cut);
    throw;
  }
  m_size = end;
  m_samples += samples.size();
}

void SampleSpill::mergeInto(SessionStore& store, std::vector<core::ServoSample>& buffer,
                            std::uint64_t& written) {
  if (m_fd < 0) return;
  std::uint64_t passed = 0;
  try {
    mergeChunks(m_fd, m_path, m_session, m_merged, m_size, passed, written, store, buffer);
    remove();
  } catch (...) {
    m_samples -= std::min(passed, m_samples);
    throw;
  }
}

std::uint64_t mergeLeftoverSpills(SessionStore& store, std::string& error) noexcept {
  std::uint64_t merged = 0;
  try {
    const std::filesystem::path db(store.path());
    if (store.path() == ":memory:" || store.path().empty()) return 0;
    const std::string prefix = db.filename().string() + ".spill.";
    const std::filesystem::path folder = db.parent_path().empty() ? "." : db.parent_path();
    std::error_code listError;
    std::vector<std::filesystem::path> spills;
    for (const auto& entry : std::filesystem::directory_iterator(folder, listError)) {
      const std::string name = entry.path().filename().string();
      if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
      if (name.find_first_not_of("0123456789", prefix.size()) != std::string::npos) continue;
      spills.push_back(entry.path());
    }
    std::vector<core::ServoSample> buffer;
    for (const std::filesystem::path& spill : spills) {
      const std::string path = spill.string();
      const int fd = open(path.c_str(), O_RDWR | O_CLOEXEC);
      if (fd < 0) continue;  // merged and deleted meanwhile
      try {
        // Held: a live recorder's (this process's or another's). Otherwise check that the
        // file locked is still the one at the path, not one a merge has just deleted.
        struct stat opened {};
        struct stat named {};
        if (flock(fd, LOCK_EX | LOCK_NB) == 0 && fstat(fd, &opened) == 0 &&
            stat(path.c_str(), &named) == 0 && opened.st_ino == named.st_ino &&
            opened.st_dev == named.st_dev) {
          FileHeader header{};
          if (!readAll(fd, path, reinterpret_cast<char*>(&header), sizeof header, 0) ||
              std::memcmp(header.magic, kMagic, sizeof kMagic) != 0) {
            throw LoadError(path, 0, "not a spill file");
          }
          if (header.version != kVersion || header.sampleSize != sizeof(core::ServoSample) ||
              header.layout != sampleLayout()) {
            throw LoadError(
                path, 0,
                "spill version " + std::to_string(header.version) + " of " +
                    std::to_string(header.sampleSize) + "-byte samples, not this build's version " +
                    std::to_string(kVersion) + " of " + std::to_string(sizeof(core::ServoSample)) +
                    "-byte samples in its layout");
          }
          std::uint64_t offset = sizeof header;
          std::uint64_t passed = 0;
          mergeChunks(fd, path, header.session, offset, static_cast<std::uint64_t>(opened.st_size),
                      passed, merged, store, buffer);
          unlink(path.c_str());
        }
      } catch (const std::exception& e) {
        error = e.what();
      }
      close(fd);
    }
  } catch (const std::exception& e) {
    error = e.what();
  } catch (...) {
    error = "unknown error while merging spill files";
  }
  return merged;
}

}  // namespace palpa::data
