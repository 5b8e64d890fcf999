#pragma once
// Output files that are never half-written. A result file either holds its previous content or the
// complete new content, even if the process is killed or the machine loses power mid-write:
// bytes go to a temporary file in the same folder, are flushed to disk, and the temporary is
// renamed over the target (rename within one file system is atomic on POSIX).
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace bagnold {

// Replaces the content of `path` with `bytes` atomically and durably (temporary file in the same
// folder, fsync, rename, fsync of the folder). The folder must exist; it is not created here, so
// that a typo in an output path is reported instead of silently creating a stray tree. On failure
// the temporary is removed, any old content of `path` is untouched, and InputError names the path
// and the OS reason.
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

// Appends `bytes` to `path` (creating it) and fsyncs. Not atomic: a crash can leave a partial tail.
// Only for append-only logs such as trajectories, where losing the last frame is acceptable and
// rewriting the whole file for every frame would be too expensive.
void append_to_file(const std::filesystem::path& path, std::string_view bytes);

// Removes the temporaries that killed writers left in `dir` (names ".<file>.<pid>-<n>-<hex>.tmp" of
// write_file_atomically whose process no longer runs); a live writer's temporaries stay. Returns how
// many it removed. The targets themselves were never touched by a killed write.
std::size_t remove_stale_temporaries(const std::filesystem::path& dir);

// The whole content of a file; InputError "cannot read [kind] 'path': reason" if it cannot be read, if
// it is a folder, or if it is not a regular file (a pipe, a device) and gives more than
// most_unsized_read_bytes.
inline constexpr std::size_t most_unsized_read_bytes = std::size_t{64} << 20;
[[nodiscard]] std::string read_file(const std::filesystem::path& path, std::string_view kind = {});

// Creates `dir` and its parents if needed. InputError naming the folder if it cannot be created,
// exists but is not a directory, or is not writable.
void ensure_directory(const std::filesystem::path& dir);

} // namespace bagnold
