#include "common/io/atomic_file.hpp"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <random>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace bagnold {

namespace {

std::string os_reason(int err) { return std::strerror(err); }

[[noreturn]] void fail_path(std::string_view what, const std::filesystem::path& path, std::string_view reason) {
  throw InputError(fmt::format("cannot {} '{}': {}", what, path.string(), reason));
}

// Closes a POSIX descriptor on scope exit unless released; keeps every error path leak-free.
class FileDescriptor {
public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  [[nodiscard]] int get() const { return fd_; }
  // Closes now and reports the result: close() can be the first place a deferred write error shows.
  int close() {
    const int rc = ::close(fd_);
    fd_ = -1;
    return rc;
  }

private:
  int fd_;
};

// Writes all bytes, retrying short writes and signals. Returns 0 or an errno value.
int write_all(int fd, std::string_view bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return 0;
}

int fsync_retry(int fd) {
  while (::fsync(fd) != 0) {
    if (errno != EINTR) return errno;
  }
  return 0;
}

std::filesystem::path folder_of(const std::filesystem::path& path) {
  const auto parent = path.parent_path();
  return parent.empty() ? std::filesystem::path(".") : parent;
}

// A name no other writer (thread or process) will pick: pid + per-process counter + random bits.
// It starts with '.' and ends in ".tmp" so that a leftover from a killed process is easy to spot.
std::filesystem::path temporary_name(const std::filesystem::path& path) {
  static std::atomic<unsigned long> counter{0};
  thread_local std::mt19937_64 bits{std::random_device{}()};
  const std::string name =
      fmt::format(".{}.{}-{}-{:x}.tmp", path.filename().string(), ::getpid(), counter++, bits() & 0xffffffu);
  return folder_of(path) / name;
}

// The writer's pid in a temporary's name, or 0 if the name is not one of ours.
long pid_in_temporary(const std::string& name) {
  if (name.size() < 6 || name.front() != '.' || !name.ends_with(".tmp")) return 0;
  const auto dash = name.rfind('-', name.size() - 5);
  if (dash == std::string::npos) return 0;
  const auto dash2 = name.rfind('-', dash - 1);
  const auto dot = dash2 == std::string::npos ? std::string::npos : name.rfind('.', dash2);
  if (dot == std::string::npos) return 0;
  try {
    return std::stol(name.substr(dot + 1, dash2 - dot - 1));
  } catch (const std::exception&) {
    return 0;
  }
}

// Opens a fresh temporary next to `path` (O_EXCL: never reuses an existing file).
int open_temporary(const std::filesystem::path& path, std::filesystem::path& tmp) {
  for (int attempt = 0; attempt < 16; ++attempt) {
    tmp = temporary_name(path);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0 || errno != EEXIST) return fd;
  }
  errno = EEXIST;
  return -1;
}

// Makes the rename itself durable. Some file systems cannot fsync a directory (EINVAL); the data
// is already safe there, so that is not an error.
int fsync_folder(const std::filesystem::path& folder) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return errno;
  FileDescriptor guard(fd);
  const int err = fsync_retry(fd);
  return err == EINVAL || err == ENOTSUP ? 0 : err;
}

// Writes, flushes to disk and closes; returns 0 or an errno value, with `step` saying which call failed.
int write_sync_close(FileDescriptor& fd, std::string_view bytes, const char*& step) {
  step = "write";
  if (const int err = write_all(fd.get(), bytes)) return err;
  step = "fsync";
  if (const int err = fsync_retry(fd.get())) return err;
  step = "close";
  if (fd.close() != 0) return errno;
  return 0;
}

} // namespace

void write_file_atomically(const std::filesystem::path& path, std::string_view bytes) {
  std::filesystem::path tmp;
  const int raw = open_temporary(path, tmp);
  if (raw < 0) {
    const int err = errno;
    fail_path("write", path,
              fmt::format("cannot create a file in folder '{}': {}", folder_of(path).string(), os_reason(err)));
  }
  FileDescriptor fd(raw);
  const char* step = "";
  int err = write_sync_close(fd, bytes, step);
  if (err == 0 && ::rename(tmp.c_str(), path.c_str()) != 0) {
    err = errno;
    step = "rename";
  }
  if (err != 0) {
    ::unlink(tmp.c_str()); // never leave a half-written temporary behind
    fail_path("write", path, fmt::format("{} failed: {}", step, os_reason(err)));
  }
  if (const int ferr = fsync_folder(folder_of(path)))
    fail_path("write", path, fmt::format("the file is in place but syncing its folder failed: {}", os_reason(ferr)));
}

void append_to_file(const std::filesystem::path& path, std::string_view bytes) {
  const int raw = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0666);
  if (raw < 0) {
    const int err = errno;
    fail_path("append to", path, os_reason(err));
  }
  FileDescriptor fd(raw);
  const char* step = "";
  if (const int err = write_sync_close(fd, bytes, step))
    fail_path("append to", path, fmt::format("{} failed: {}", step, os_reason(err)));
}

std::size_t remove_stale_temporaries(const std::filesystem::path& dir) {
  std::size_t removed = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const long pid = pid_in_temporary(e.path().filename().string());
    if (pid <= 0) continue;
    // kill(pid, 0) probes without signalling: ESRCH means no such process.
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    if (std::filesystem::remove(e.path(), ec)) ++removed;
  }
  return removed;
}

std::string read_file(const std::filesystem::path& path, std::string_view kind) {
  const std::string what = kind.empty() ? std::string("read") : fmt::format("read {}", kind);
  const int raw = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (raw < 0) {
    const int err = errno;
    fail_path(what, path, os_reason(err));
  }
  FileDescriptor fd(raw);
  // A regular file ends where its size says. Anything else (a pipe, a device) may never end (/dev/zero
  // as a case file read forever; as a checkpoint it filled the memory): read up to a limit.
  struct stat info {};
  if (::fstat(fd.get(), &info) != 0) {
    const int err = errno;
    fail_path(what, path, os_reason(err));
  }
  if (S_ISDIR(info.st_mode)) fail_path(what, path, "it is a folder");
  const bool regular = S_ISREG(info.st_mode);
  std::string out;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd.get(), buffer, sizeof buffer);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      fail_path(what, path, os_reason(err));
    }
    out.append(buffer, static_cast<std::size_t>(n));
    if (!regular && out.size() > most_unsized_read_bytes)
      fail_path(what, path,
                fmt::format("it is not a regular file (a pipe or a device) and gave more than {} MiB, the most read "
                            "from one",
                            most_unsized_read_bytes >> 20));
  }
  return out;
}

void ensure_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  // create_directories reports an existing non-directory inconsistently across library versions,
  // so check the outcome rather than the error code alone.
  if (!std::filesystem::is_directory(dir)) {
    const std::string reason = ec ? ec.message() : std::string("it exists and is not a folder");
    fail_path("create output folder", dir, reason);
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    const int err = errno;
    fail_path("write into output folder", dir, os_reason(err));
  }
}

} // namespace bagnold
