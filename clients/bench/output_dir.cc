// OutputDir: the staging folder, the lock, the manifest and the commit of output_dir.h.
#include "clients/bench/output_dir.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <system_error>

#include <nlohmann/json.hpp>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace atom::bench {
namespace {

namespace fs = std::filesystem;

std::string Errno() { return std::strerror(errno); }

// "123" → 123; nullopt unless all digits (and a pid's range).
std::optional<pid_t> ParsePid(std::string_view digits) {
  if (digits.empty() || digits.size() > 9 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return absl::ascii_isdigit(c); })) {
    return std::nullopt;
  }
  std::int32_t pid = 0;
  if (!absl::SimpleAtoi(absl::string_view(digits.data(), digits.size()), &pid) || pid <= 0) return std::nullopt;
  return static_cast<pid_t>(pid);
}

bool ProcessGone(pid_t pid) { return ::kill(pid, 0) != 0 && errno == ESRCH; }

// Writes all of `contents` to a new file `path` and closes it, checking every step.
absl::Status WriteWholeFile(const fs::path& path, std::string_view contents) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return absl::InternalError(absl::StrCat("cannot create ", path.string(), ": ", Errno()));
  std::size_t done = 0;
  while (done < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n < 0 ? Errno() : "nothing written";
      ::close(fd);
      return absl::InternalError(absl::StrCat("cannot write ", path.string(), ": ", why));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) return absl::InternalError(absl::StrCat("cannot write ", path.string(), ": ", Errno()));
  return absl::OkStatus();
}

// fsync of a file or a folder: what was renamed or written survives a power loss.
absl::Status Sync(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return absl::InternalError(absl::StrCat("cannot open ", path.string(), ": ", Errno()));
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  // EINVAL: the file system cannot sync this kind of file (nothing to lose).
  if (rc != 0 && error != EINVAL) {
    return absl::InternalError(absl::StrCat("cannot sync ", path.string(), ": ", std::strerror(error)));
  }
  return absl::OkStatus();
}

// The manifest's "sets" object, or an empty object if there is no readable manifest.
nlohmann::json ReadSets(const fs::path& manifest) {
  std::ifstream in(manifest, std::ios::binary);
  if (!in) return nlohmann::json::object();
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("sets") || !j["sets"].is_object()) return nlohmann::json::object();
  return j["sets"];
}

}  // namespace

bool IsPlainOutputName(std::string_view name) {
  return !name.empty() && name != "." && name != ".." && name.front() != '.' &&
         name.find('/') == std::string_view::npos && name.find('\0') == std::string_view::npos &&
         name != OutputDir::kManifest;
}

absl::StatusOr<std::unique_ptr<OutputDir>> OutputDir::Open(const fs::path& dir, std::string mode,
                                                           std::vector<std::string> command) {
  const std::string flag = absl::StrCat("--out '", dir.string(), "'");
  if (dir.empty()) return absl::InvalidArgumentError("--out: empty; give an output folder");
  std::error_code ec;
  const bool created = fs::create_directories(dir, ec);
  if (ec) return absl::InvalidArgumentError(absl::StrCat(flag, ": cannot create the folder: ", ec.message()));
  if (!fs::is_directory(dir, ec)) return absl::InvalidArgumentError(absl::StrCat(flag, ": is not a folder"));
  const fs::path lock_path = dir / kLockFile;
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(flag, ": cannot write into the folder (creating ", lock_path.string(), ": ", Errno(), ")"));
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const bool busy = errno == EWOULDBLOCK;
    const std::string why = Errno();
    ::close(fd);
    if (busy) {
      return absl::FailedPreconditionError(absl::StrCat(flag,
                                                        ": another atom-bench is writing into this folder (it holds ",
                                                        lock_path.string(), "); wait for it or choose another --out"));
    }
    return absl::InvalidArgumentError(absl::StrCat(flag, ": cannot lock ", lock_path.string(), ": ", why));
  }
  std::unique_ptr<OutputDir> out(new OutputDir(dir, std::move(mode), std::move(command), fd));
  out->created_ = created;
  out->RemoveLeftovers();
  out->staging_ = dir / absl::StrCat(kStagingPrefix, ::getpid());
  fs::create_directory(out->staging_, ec);
  if (ec) {
    return absl::InvalidArgumentError(absl::StrCat(flag, ": cannot write into the folder (creating ",
                                                   out->staging_.string(), ": ", ec.message(), ")"));
  }
  return out;
}

OutputDir::~OutputDir() {
  std::error_code ignored;
  if (!committed_ && !staging_.empty()) fs::remove_all(staging_, ignored);
  if (!committed_ && created_) fs::remove(dir_ / kLockFile, ignored);  // a failed first run leaves no trace
  if (lock_fd_ >= 0) ::close(lock_fd_);
  if (!committed_ && created_) fs::remove(dir_, ignored);  // only if empty
}

void OutputDir::RemoveLeftovers() {
  std::error_code ec;
  std::vector<fs::path> stale;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir_, ec)) {
    const std::string name = entry.path().filename().string();
    if (absl::StartsWith(name, kStagingPrefix)) {
      // With the lock held, no live atom-bench writes into this folder: every staging folder is
      // an interrupted run's (whatever process now has its pid).
      if (ParsePid(std::string_view(name).substr(std::strlen(kStagingPrefix))).has_value())
        stale.push_back(entry.path());
      continue;
    }
    // NAME.tmp.PID: written by a version without staging folders, or by another writer that
    // does not take the lock: removed only once its process is gone.
    const std::size_t tmp = name.rfind(".tmp.");
    if (tmp == std::string::npos || tmp == 0 || !entry.is_regular_file(ec)) continue;
    const std::optional<pid_t> pid = ParsePid(std::string_view(name).substr(tmp + 5));
    if (pid.has_value() && *pid != ::getpid() && ProcessGone(*pid)) stale.push_back(entry.path());
  }
  for (const fs::path& path : stale) {
    std::error_code ignored;
    if (fs::remove_all(path, ignored) > 0) removed_leftovers_.push_back(path.filename().string());
  }
}

absl::Status OutputDir::Write(const std::string& name, std::string_view contents) {
  if (!IsPlainOutputName(name)) return absl::InternalError(absl::StrCat("not an output file name: '", name, "'"));
  if (absl::Status s = WriteWholeFile(staging_ / name, contents); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat("--out '", dir_.string(), "': ", s.message()));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<std::string>> OutputDir::Commit(const std::set<std::string>* only) {
  const std::string where = absl::StrCat("--out '", dir_.string(), "'");
  // The set: the staged regular files (plots included), sorted by name.
  std::map<std::string, std::uintmax_t> files;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(staging_, ec)) {
    const std::string name = entry.path().filename().string();
    if (!IsPlainOutputName(name) || !entry.is_regular_file(ec)) continue;
    if (only != nullptr && only->count(name) == 0) continue;
    files[name] = entry.file_size(ec);
    if (ec)
      return absl::InternalError(absl::StrCat(where, ": cannot stat ", entry.path().string(), ": ", ec.message()));
  }
  if (ec) return absl::InternalError(absl::StrCat(where, ": cannot list ", staging_.string(), ": ", ec.message()));
  for (const auto& [name, bytes] : files) {
    if (absl::Status s = Sync(staging_ / name); !s.ok())
      return absl::Status(s.code(), absl::StrCat(where, ": ", s.message()));
  }

  nlohmann::json sets = ReadSets(dir_ / kManifest);
  const nlohmann::json previous = sets.contains(mode_) ? sets[mode_] : nlohmann::json::object();
  // From here until the new manifest is in, the folder has no manifest: it is not one run's set.
  fs::remove(dir_ / kManifest, ec);
  if (ec) return absl::InternalError(absl::StrCat(where, ": cannot remove the old ", kManifest, ": ", ec.message()));
  for (const auto& [name, bytes] : files) {
    fs::rename(staging_ / name, dir_ / name, ec);
    if (ec) {
      return absl::InternalError(absl::StrCat(where, ": cannot move ", name, " in (", ec.message(),
                                              "); the folder has no ", kManifest, " and holds no complete run"));
    }
  }
  if (previous.contains("files") && previous["files"].is_object()) {
    for (const auto& [name, bytes] : previous["files"].items()) {
      if (IsPlainOutputName(name) && files.count(name) == 0) {
        std::error_code ignored;
        fs::remove(dir_ / name, ignored);
      }
    }
  }
  nlohmann::json listed = nlohmann::json::object();
  for (const auto& [name, bytes] : files) listed[name] = bytes;
  sets[mode_] = {{"command", command_}, {"files", std::move(listed)}};
  const nlohmann::json manifest = {{"tool", "atom-bench"}, {"sets", std::move(sets)}};
  const fs::path staged_manifest = staging_ / kManifest;
  if (absl::Status s = WriteWholeFile(staged_manifest,
                                      manifest.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
      !s.ok()) {
    return absl::Status(s.code(), absl::StrCat(where, ": ", s.message()));
  }
  if (absl::Status s = Sync(staged_manifest); !s.ok())
    return absl::Status(s.code(), absl::StrCat(where, ": ", s.message()));
  fs::rename(staged_manifest, dir_ / kManifest, ec);
  if (ec) return absl::InternalError(absl::StrCat(where, ": cannot move ", kManifest, " in: ", ec.message()));
  if (absl::Status s = Sync(dir_); !s.ok()) return absl::Status(s.code(), absl::StrCat(where, ": ", s.message()));
  committed_ = true;
  fs::remove_all(staging_, ec);  // what is left: excluded files, subfolders a plot script made
  std::vector<std::string> names;
  for (const auto& [name, bytes] : files) names.push_back(name);
  return names;
}

}  // namespace atom::bench
