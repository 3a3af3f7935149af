// atom-bench's output folder (--out DIR): the files of one run replace those of the previous run
// as a set, so that DIR never holds a new metrics.csv beside an old summary.json.
//
// The rule:
//  1. Before the run (Open): DIR is created if missing and must be a writable folder (else a flag
//     error, exit 2, before any work). DIR/.atom-bench.lock is locked (flock) for the whole run:
//     a second atom-bench writing into the same DIR is refused. Leftovers of runs that died
//     (SIGKILL, power loss) are removed: staging folders DIR/.atom-bench-staging.PID, and
//     temporary files NAME.tmp.PID whose process no longer exists.
//  2. During the run, every file (data, plots) is written into a fresh staging folder
//     DIR/.atom-bench-staging.<own pid>; DIR itself is not touched, so an interrupted run leaves
//     the previous run's set exactly as it was.
//  3. At the end (Commit): DIR/manifest.json is removed, the staged files are fsync'ed and renamed
//     into DIR, the files that the previous manifest listed for the same mode and this run did not
//     write (e.g. the plots of a scenario no longer run) are removed, and the new manifest.json is
//     renamed in last. manifest.json lists, per mode ("closed_loop", "dataset"), the command line
//     and every file with its size in bytes.
// So: the files listed in DIR/manifest.json are one run's set (per mode); a DIR without
// manifest.json was caught in the middle of a commit (a window of milliseconds) and holds no
// consistent set. Files the manifest does not list (the user's own, or outputs of a version
// without manifests) are never removed.
#pragma once

#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace atom::bench {

class OutputDir {
 public:
  static constexpr char kManifest[] = "manifest.json";
  static constexpr char kLockFile[] = ".atom-bench.lock";
  static constexpr char kStagingPrefix[] = ".atom-bench-staging.";

  // Step 1 of the rule. InvalidArgument (naming --out and the reason) if DIR cannot be created
  // or written; FailedPrecondition if another atom-bench holds DIR's lock. `mode` names this
  // run's set in the manifest; `command` is recorded there. Removed leftovers are listed in
  // removed_leftovers().
  static absl::StatusOr<std::unique_ptr<OutputDir>> Open(const std::filesystem::path& dir, std::string mode,
                                                         std::vector<std::string> command);
  // Removes the staging folder unless committed (and DIR itself if Open created it and it is
  // empty again); releases the lock.
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  // Where this run writes (step 2): every regular file directly in it is part of the set.
  const std::filesystem::path& staging() const { return staging_; }
  // Writes `name` (a plain file name) into the staging folder, checking every write.
  absl::Status Write(const std::string& name, std::string_view contents);
  // Step 3. Commits the regular files directly in staging() whose names are plain
  // (IsPlainOutputName) — only those in `only` if given; the others are dropped. Returns the
  // committed names, sorted. After an error the folder has no manifest (say so to the user).
  absl::StatusOr<std::vector<std::string>> Commit(const std::set<std::string>* only = nullptr);

  const std::vector<std::string>& removed_leftovers() const { return removed_leftovers_; }

 private:
  OutputDir(std::filesystem::path dir, std::string mode, std::vector<std::string> command, int lock_fd)
      : dir_(std::move(dir)), mode_(std::move(mode)), command_(std::move(command)), lock_fd_(lock_fd) {}
  void RemoveLeftovers();

  std::filesystem::path dir_;
  std::string mode_;
  std::vector<std::string> command_;
  int lock_fd_ = -1;
  bool created_ = false;  // DIR did not exist: an uncommitted run removes it again
  std::filesystem::path staging_;
  bool committed_ = false;
  std::vector<std::string> removed_leftovers_;
};

// True if `name` is a file name a manifest may list: no path separator, not "." or "..", not
// hidden, not the manifest itself.
bool IsPlainOutputName(std::string_view name);

}  // namespace atom::bench
