#include "io/owned_folder.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>

#include "io/atomic_file.h"

namespace glass {

namespace fs = std::filesystem;

namespace {

// Paths glass leaves in any owned folder: WriteFileAtomic's temporaries and the staging folders
// of owned folders nested in it (a compare's runs), both from a killed process.
const char* kTemporary = R"(.*\.tmp\.\d+\.\d+)";
const char* kStaging = R"((.*/)?\.[^/]+\.creating-[A-Za-z0-9]{6}(/.*)?)";

bool MatchesAny(const std::string& rel, const std::vector<std::regex>& patterns) {
  for (const std::regex& p : patterns)
    if (std::regex_match(rel, p)) return true;
  return false;
}

std::vector<std::regex> Compile(const std::vector<std::string>& patterns) {
  std::vector<std::regex> out;
  for (const std::string& p : patterns) out.emplace_back(p, std::regex::ECMAScript);
  out.emplace_back(kStaging, std::regex::ECMAScript);
  return out;
}

std::string FirstLine(const std::string& text) { return text.substr(0, text.find('\n')); }

// Every entry under `dir` (relative paths), deepest first, when all are glass's; else the
// foreign ones in `foreign`.
Status Walk(const std::string& dir, const FolderKind& kind, std::vector<std::string>* owned,
            std::vector<std::string>* foreign) {
  std::vector<std::string> file_patterns = kind.files;
  file_patterns.push_back(kMarkerFile);
  file_patterns.push_back(kTemporary);
  const std::vector<std::regex> files = Compile(file_patterns), folders = Compile(kind.folders);
  std::error_code ec;
  fs::recursive_directory_iterator it(dir, ec), end;
  if (ec) return IoError(dir + ": cannot list the folder (" + ec.message() + ")");
  for (; it != end; it.increment(ec)) {
    if (ec) return IoError(dir + ": cannot list the folder (" + ec.message() + ")");
    const std::string rel = fs::relative(it->path(), dir, ec).generic_string();
    const fs::file_status st = it->symlink_status(ec);
    const bool is_dir = fs::is_directory(st);
    const bool ours =
        is_dir ? MatchesAny(rel, folders) : fs::is_regular_file(st) && MatchesAny(rel, files);
    if (!ours) {
      if (foreign->size() < 5) foreign->push_back(rel + (is_dir ? "/" : ""));
      if (is_dir) it.disable_recursion_pending();
    } else {
      owned->push_back(rel);
    }
  }
  // Deepest first, so that each folder is empty when it is removed.
  std::sort(owned->begin(), owned->end(), [](const std::string& a, const std::string& b) {
    return std::count(a.begin(), a.end(), '/') > std::count(b.begin(), b.end(), '/');
  });
  return Status::Ok();
}

}  // namespace

std::string NormalizeFolder(const std::string& dir) {
  if (dir.empty()) return ".";
  std::string d = dir;
  while (d.size() > 1 && d.back() == '/') d.pop_back();
  return d;
}

bool IsOwnedFolder(const std::string& dir, const FolderKind& kind) {
  const std::string marker = NormalizeFolder(dir) + "/" + kMarkerFile;
  std::error_code ec;
  if (!fs::is_regular_file(marker, ec)) return false;
  Result<std::string> text = ReadFileToString(marker);
  return text.ok() && FirstLine(*text) == kind.marker;
}

Result<FolderLock> FolderLock::Acquire(const std::string& dir_in, const FolderKind& kind) {
  const std::string dir = NormalizeFolder(dir_in);
  if (!IsOwnedFolder(dir, kind)) return InvalidArgument(dir + " is not " + kind.description);
  const std::string marker = dir + "/" + kMarkerFile;
  const int fd = ::open(marker.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return IoError(marker + ": cannot open (" + std::strerror(errno) + ")");
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd);
    if (err == EWOULDBLOCK)
      return IoError(dir + " is in use: another glass process holds its lock (" + marker +
                     "); wait for it to finish or stop it, then --resume");
    return IoError(marker + ": cannot lock (" + std::strerror(err) + ")");
  }
  return FolderLock(fd);
}

FolderLock& FolderLock::operator=(FolderLock&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the last descriptor releases the flock
}

namespace {

// The absolute target of `out` ("runs/a/" → /…/runs/a), or an error for "." or "/".
Result<fs::path> Target(const std::string& out) {
  const fs::path abs = fs::absolute(NormalizeFolder(out)).lexically_normal();
  const fs::path target = abs.has_filename() ? abs : abs.parent_path();
  const fs::path name = target.filename();
  if (name.empty() || name == "." || name == "..")
    return InvalidArgument(out + ": give the folder a name (e.g. --out runs/a)");
  return target;
}

// Whether `target` may become a new folder of `kind`; with `lock` (an existing folder of the
// kind, replaced with force) its lock is taken and its entries listed in `old_entries`.
Status Check(const std::string& out, const fs::path& target, const FolderKind& kind, bool force,
             std::optional<FolderLock>* lock, std::vector<std::string>* old_entries) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target, ec);
  if (!fs::exists(st)) return Status::Ok();
  if (IsOwnedFolder(target, kind) && !fs::is_symlink(st)) {
    if (!force)
      return InvalidArgument(out + " holds " + kind.description +
                             ": pass --resume to continue it or --force to replace it");
    Result<FolderLock> l = FolderLock::Acquire(target, kind);
    if (!l.ok()) return l.status();
    std::vector<std::string> owned, foreign;
    GLASS_RETURN_IF_ERROR(Walk(target, kind, &owned, &foreign));
    if (!foreign.empty()) {
      std::string list;
      for (const std::string& f : foreign) list += (list.empty() ? "" : ", ") + f;
      return InvalidArgument(out + " holds files glass did not write (" + list +
                             "); --force replaces only glass's own files: move them away");
    }
    if (lock) lock->emplace(std::move(*l));
    if (old_entries) *old_entries = std::move(owned);
    return Status::Ok();
  }
  if (!fs::is_directory(st) || !fs::is_empty(target, ec))
    return InvalidArgument(out + " exists and is not " + kind.description +
                           "; choose another --out (glass does not touch it)");
  return Status::Ok();
}

}  // namespace

Status CheckCreatable(const std::string& out, const FolderKind& kind, bool force) {
  Result<fs::path> target = Target(out);
  if (!target.ok()) return target.status();
  return Check(out, *target, kind, force, nullptr, nullptr);
}

Status CreateOwnedFolder(const std::string& out_in, const FolderKind& kind, bool force,
                         const std::function<Status(const std::string& staging)>& fill) {
  const std::string out = NormalizeFolder(out_in);
  Result<fs::path> target_or = Target(out);
  if (!target_or.ok()) return target_or.status();
  const fs::path target = *target_or;
  const fs::path name = target.filename();
  std::error_code ec;
  std::optional<FolderLock> lock;
  std::vector<std::string> old_entries;
  GLASS_RETURN_IF_ERROR(Check(out, target, kind, force, &lock, &old_entries));

  // Build in a staging folder of glass's own beside the target.
  fs::create_directories(target.parent_path(), ec);
  if (ec)
    return IoError(target.parent_path().string() + ": cannot create folder (" + ec.message() + ")");
  std::string pattern = target.parent_path() / ("." + name.string() + ".creating-XXXXXX");
  if (!::mkdtemp(pattern.data()))
    return IoError(pattern + ": cannot create a staging folder (" + std::strerror(errno) + ")");
  const std::string staging = pattern;
  Status s = fill(staging);
  if (s.ok()) s = WriteFileAtomic(staging + "/" + kMarkerFile, kind.marker + "\n");
  if (s.ok()) {
    // The old folder's files, deepest first; only what Walk found to be glass's.
    for (const std::string& rel : old_entries) {
      fs::remove(target / rel, ec);
      if (ec) {
        s = IoError((target / rel).string() + ": cannot remove (" + ec.message() + ")");
        break;
      }
    }
  }
  if (s.ok()) {
    fs::rename(staging, target, ec);  // onto an absent or empty folder
    if (ec) s = IoError(out + ": cannot move the new folder into place (" + ec.message() + ")");
  }
  if (!s.ok()) fs::remove_all(staging, ec);  // the staging folder is glass's own
  return s;
}

}  // namespace glass
