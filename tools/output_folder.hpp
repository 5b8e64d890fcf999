#pragma once
// The output folder of a command (`--out`), checked before anything runs: a name the file system cannot
// take would otherwise fail only when the first file is written, after the run ('failed: filesystem
// error: status: File name too long', exit 1, for a 300-character --out).
#include <climits>
#include <filesystem>
#include <string>
#include <string_view>

#include <fmt/format.h>
#include <unistd.h>

#include "common/errors.hpp"

namespace bagnold::cli {

// InputError naming `what` when a part of `folder` is longer than the file system takes in one name, or
// the whole path, with `room` characters more for what the command writes inside it, is longer than
// a path may be.
inline void require_usable_folder(std::string_view what, const std::filesystem::path& folder, std::size_t room) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // The longest name the nearest existing folder above it takes (255 on the usual file systems).
  fs::path probe = fs::absolute(folder, ec).parent_path();
  while (!probe.empty() && !fs::is_directory(probe, ec) && probe != probe.parent_path()) probe = probe.parent_path();
  long most_name = probe.empty() ? -1 : pathconf(probe.c_str(), _PC_NAME_MAX);
  if (most_name <= 0) most_name = 255;
  for (const fs::path& part : folder) {
    const std::string name = part.string();
    if (name.size() > static_cast<std::size_t>(most_name))
      throw InputError(fmt::format("{} = '{}...': its part '{}...' is {} characters long, more than the {} this "
                                   "file system takes in one name: allowed: parts up to {} characters",
                                   what, folder.string().substr(0, 40), name.substr(0, 20), name.size(), most_name,
                                   most_name));
  }
  const std::size_t length = fs::absolute(folder, ec).string().size();
  if (length + room > PATH_MAX)
    throw InputError(fmt::format("{} = '{}...': the folder's path is {} characters long, and with the {} of the "
                                 "files the command writes inside it longer than the {} a path may be: allowed: "
                                 "a path up to {} characters",
                                 what, folder.string().substr(0, 40), length, room, PATH_MAX, PATH_MAX - room));
}

} // namespace bagnold::cli
