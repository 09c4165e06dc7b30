// Folders that glass creates and owns (an augment run, a compare): recognised by the content of
// a marker file, not by the presence of some file name; created atomically (built in a unique
// staging folder of glass's own, then renamed into place); replaced with --force only when every
// file in them is one glass writes there; and locked (flock) by the process that writes them.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "common/status.h"

namespace glass {

// What kind of folder glass owns, and which paths in it glass writes.
struct FolderKind {
  // The marker file's first line, e.g. "glass augment run 1" (a format version at the end).
  std::string marker;
  // What the folder is called in messages: "a glass augment run".
  std::string description;
  // ECMAScript regexes on '/'-separated paths relative to the folder: the files glass writes
  // (the marker file and WriteFileAtomic's temporaries are always included) ...
  std::vector<std::string> files;
  // ... and the folders it creates.
  std::vector<std::string> folders;
};

// The marker file of every owned folder (it is also the lock file).
inline constexpr const char* kMarkerFile = "glass-folder";

// `dir` without trailing separators ("out/" → "out", "/" stays "/"); "" becomes ".".
std::string NormalizeFolder(const std::string& dir);

// True when `dir/glass-folder` is a regular file whose first line is kind.marker.
bool IsOwnedFolder(const std::string& dir, const FolderKind& kind);

// An exclusive advisory lock (flock) on an owned folder's marker file, held for the object's
// life; the holder's pid is written on the marker's second line for the message a second process
// gets. Released when the object dies or the process exits (a killed run leaves no stale lock).
class FolderLock {
 public:
  // Error (kIoError) naming the folder and the holder's pid when another process holds it.
  static Result<FolderLock> Acquire(const std::string& dir, const FolderKind& kind);
  FolderLock(FolderLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  FolderLock& operator=(FolderLock&& o) noexcept;
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  ~FolderLock();

 private:
  explicit FolderLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

// Whether CreateOwnedFolder(out, kind, force, …) may go ahead, checked before expensive work: an
// error for a folder that is not empty and not of this kind, for one of this kind without
// `force`, and for one with files glass did not write or held by another process.
Status CheckCreatable(const std::string& out, const FolderKind& kind, bool force);

// Creates the owned folder `out`: `fill` writes its contents into a fresh staging folder (a
// unique sibling `.NAME.creating-XXXXXX` made by mkdtemp, so nothing of the user's is ever
// touched), the marker is added, and the staging folder is renamed onto `out`. `out` may be
// absent or an empty folder; a folder of this kind is replaced only with `force`, only when no
// other process holds its lock, and only when every entry in it is glass's (else the error names
// the first foreign files and nothing is removed). On any failure `out` is as it was and the
// staging folder is removed.
Status CreateOwnedFolder(const std::string& out, const FolderKind& kind, bool force,
                         const std::function<Status(const std::string& staging)>& fill);

}  // namespace glass
