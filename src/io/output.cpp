#include "bbn/io/output.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <string_view>

#include "bbn/core/error.hpp"

namespace bbn::io {

namespace fs = std::filesystem;

std::string to_string(Format f) {
  switch (f) {
    case Format::Csv:
      return "CSV";
    case Format::Svg:
      return "SVG";
    case Format::Png:
      return "PNG";
    case Format::Json:
      return "JSON";
    case Format::Ply:
      return "PLY";
    case Format::Off:
      return "OFF";
    case Format::Avi:
      return "AVI";
    case Format::Mp4:
      return "MP4";
    case Format::Pfm:
      return "PFM";
    case Format::Tiff:
      return "TIFF";
  }
  return "?";
}

std::string extension(Format f) {
  std::string e = to_string(f);
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return "." + e;
}

namespace {

std::string lower_extension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// ---- the temporaries of a commit in progress or of a TemporaryFile, for the signal handler ----
// Plain arrays and sig_atomic_t only: the handler may use nothing else (async-signal safety). A
// slot is in use while its first byte is not NUL; g_temp_count is the highest slot ever used + 1.
constexpr int kMaxTemps = 64;
char g_temps[kMaxTemps][PATH_MAX];
volatile std::sig_atomic_t g_temp_count = 0;
std::mutex g_registry_mutex;  // between threads registering (the handler takes no lock)
std::atomic<unsigned> g_serial{0};
// Who owns the temporaries now: the commit may claim the renames only while no handler runs, and a
// handler (on whichever thread the signal lands) may remove them only while no renames run.
enum State : int { kIdle = 0, kRenaming = 1, kHandling = 2 };
std::atomic<int> g_state{kIdle};
static_assert(std::atomic<int>::is_always_lock_free);  // so the handler may use it
volatile std::sig_atomic_t g_pending = 0;              // a signal that arrived during the renames
volatile std::sig_atomic_t g_written = 0;              // a commit has completed
bool g_stderr_tty = false;

void write_stderr(const char* s) {
  const ssize_t r = ::write(STDERR_FILENO, s, std::strlen(s));
  (void)r;
}

void remove_temps() {
  for (int i = 0; i < g_temp_count; ++i)
    if (g_temps[i][0]) ::unlink(g_temps[i]);
}

extern "C" void on_interrupt(int sig) {
  int idle = kIdle;
  if (!g_state.compare_exchange_strong(idle, kHandling)) {
    if (idle == kRenaming) g_pending = sig;  // the commit exits with 128 + sig when it is done
    return;                                  // (or another handler is already exiting)
  }
  remove_temps();
  if (g_stderr_tty) write_stderr("\r\033[K");
  if (g_written)
    write_stderr(sig == SIGINT ? "bbn: interrupted (SIGINT) after the outputs were written\n"
                               : "bbn: terminated (SIGTERM) after the outputs were written\n");
  else
    write_stderr(sig == SIGINT ? "bbn: interrupted (SIGINT): no output was written\n"
                               : "bbn: terminated (SIGTERM): no output was written\n");
  ::_exit(128 + sig);
}

// A handler is removing the temporaries and exiting on another thread: wait for it.
[[noreturn]] void await_handler() {
  for (;;) ::pause();
}

// The renames are done: a signal that arrived meanwhile is handled now.
void finish_renames() {
  g_written = 1;
  g_state.store(kIdle);
  if (g_pending) {
    const int sig = g_pending;
    write_stderr(sig == SIGINT ? "bbn: interrupted (SIGINT) after the outputs were written\n"
                               : "bbn: terminated (SIGTERM) after the outputs were written\n");
    ::_exit(128 + sig);
  }
}

// Registers a temporary's path in a free slot before the file exists; the first byte is written
// last, so that the handler sees either nothing or the whole path. -1 if every slot is taken.
int register_temp(const std::string& path) {
  const std::lock_guard<std::mutex> lock(g_registry_mutex);
  for (int i = 0; i < kMaxTemps; ++i) {
    if (g_temps[i][0]) continue;
    std::memcpy(g_temps[i] + 1, path.c_str() + 1, path.size());  // the NUL included
    if (i >= g_temp_count) g_temp_count = i + 1;
    std::atomic_signal_fence(std::memory_order_seq_cst);
    std::atomic_thread_fence(std::memory_order_seq_cst);
    g_temps[i][0] = path[0];
    return i;
  }
  return -1;
}

void release_temp(int slot) {
  if (slot < 0) return;
  const std::lock_guard<std::mutex> lock(g_registry_mutex);
  g_temps[slot][0] = 0;
}

struct FileId {
  bool exists = false;
  mode_t mode = 0;
  std::uint64_t dev = 0, ino = 0;
};
FileId stat_id(const std::string& p) {
  struct stat st {};
  FileId id;
  if (::stat(p.c_str(), &st) == 0) {
    id.exists = true;
    id.mode = st.st_mode;
    id.dev = std::uint64_t(st.st_dev), id.ino = std::uint64_t(st.st_ino);
  }
  return id;
}

// Creates the empty temporary `.NAME.bbn-PID-K.tmp` + `suffix` beside `target`, registered for the
// signal handler before it exists (a signal between open() and the registration cannot leak it).
// Returns its descriptor and sets `tmp` and `slot`; -1 with errno set on failure (EMFILE: the
// registry is full).
int open_temp(const fs::path& target, const std::string& suffix, std::string& tmp, int& slot) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    tmp = (target.parent_path() / fmt::format(".{}.bbn-{}-{}.tmp{}", target.filename().string(),
                                              ::getpid(), g_serial++, suffix))
              .string();
    if (tmp.size() >= PATH_MAX) {
      errno = ENAMETOOLONG;
      return -1;
    }
    if ((slot = register_temp(tmp)) < 0) {
      errno = EMFILE;
      return -1;
    }
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) {
      const int err = errno;
      release_temp(slot);
      slot = -1;
      if (err != EEXIST) {
        errno = err;
        return -1;
      }
      continue;
    }
    if (g_state.load() == kHandling) {  // it may have swept before this file existed
      ::unlink(tmp.c_str());
      await_handler();
    }
    return fd;
  }
  errno = EEXIST;
  return -1;
}

// Follows a chain of symlinks to the path that would be written (which may not exist yet).
std::string resolve_links(const std::string& path) {
  fs::path p(path);
  for (int hop = 0; hop < 40; ++hop) {
    struct stat st {};
    // Not normalised: "sl/../x" must mean what the kernel makes of it when sl is a link.
    if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p.string();
    char buf[PATH_MAX];
    const ssize_t n = ::readlink(p.c_str(), buf, sizeof buf - 1);
    if (n < 0) break;
    const fs::path t(std::string(buf, std::size_t(n)));
    p = t.is_absolute() ? t : p.parent_path() / t;
  }
  throw InputError(fmt::format("cannot write '{}': too many levels of symbolic links", path));
}

std::string comparable(const std::string& resolved) {
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(resolved, ec);
  return ec ? resolved : c.string();
}

bool write_all(int fd, const std::string& bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += n, left -= std::size_t(n);
  }
  return true;
}

}  // namespace

bool format_of_extension(const std::string& path, Format& out) {
  const std::string e = lower_extension(path);
  if (e == ".tif") {
    out = Format::Tiff;
    return true;
  }
  for (Format f : {Format::Csv, Format::Svg, Format::Png, Format::Json, Format::Ply, Format::Off,
                   Format::Avi, Format::Mp4, Format::Pfm, Format::Tiff})
    if (e == extension(f)) {
      out = f;
      return true;
    }
  return false;
}

void OutputSet::add_input(const std::string& path) {
  if (path.empty() || path == "-") return;
  const std::string r = resolve_links(path);
  inputs_.push_back(comparable(r));
  const FileId id = stat_id(r);
  if (id.exists) input_ids_.emplace_back(id.dev, id.ino);
}

void OutputSet::plan(const std::string& path, Format format, const std::string& option) {
  plan_new(path, format, option);
}

namespace {
// The descriptor a path names through /dev/fd or /proc/self/fd (following links to get there),
// or -1.
int descriptor_of(const std::string& path) {
  std::string p = path;
  for (int hop = 0; hop < 8; ++hop) {
    for (const char* prefix : {"/proc/self/fd/", "/dev/fd/"}) {
      const std::string_view pre(prefix);
      if (p.compare(0, pre.size(), pre) == 0) {
        int fd = -1;
        const auto [ptr, ec] = std::from_chars(p.data() + pre.size(), p.data() + p.size(), fd);
        return ec == std::errc() && ptr == p.data() + p.size() ? fd : -1;
      }
    }
    char buf[PATH_MAX];
    const ssize_t n = ::readlink(p.c_str(), buf, sizeof buf - 1);
    if (n < 0) return -1;
    const fs::path t(std::string(buf, std::size_t(n)));
    p = (t.is_absolute() ? t : fs::path(p).parent_path() / t).string();
  }
  return -1;
}
}  // namespace

bool is_special_file(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode);
}

namespace {
// ".png" has no extension to std::filesystem (it is a hidden file's stem), but as an output name
// it says PNG as plainly as "x.png" does.
std::string named_extension(const std::string& path) {
  const fs::path p(path);
  const std::string name = p.filename().string();
  if (p.extension().empty() && name.size() > 1 && name[0] == '.' &&
      name.find('.', 1) == std::string::npos)
    return name;
  return p.extension().string();
}
}  // namespace

OutputSet::Target& OutputSet::plan_new(const std::string& path, Format format,
                                       const std::string& option) {
  if (path.empty()) throw InputError(fmt::format("{} needs a file name", option));
  Target t;
  t.path = path, t.format = format, t.option = option;
  if (path == "-") {
    if (stdout_planned_)
      throw InputError(
          fmt::format("{} -: only one output can go to standard output ('-') in one run", option));
    if ((format == Format::Png || format == Format::Ply || format == Format::Pfm ||
         format == Format::Tiff) &&
        ::isatty(STDOUT_FILENO))
      throw InputError(
          fmt::format("{} -: refusing to write a binary {} to a terminal; redirect "
                      "standard output or name a file",
                      option, to_string(format)));
    t.is_stdout = true;
    t.fd = STDOUT_FILENO;
    stdout_planned_ = true;
    targets_.push_back(std::move(t));
    return targets_.back();
  }
  // One of this process's open files (/dev/stdout, /dev/fd/N, /proc/self/fd/N): written to that
  // descriptor itself, which keeps its mode (a shell's >> appends) and whatever it is.
  if ((t.fd = descriptor_of(path)) >= 0) {
    t.through = true;
    t.resolved = path;
    targets_.push_back(std::move(t));
    return targets_.back();
  }
  // A special file is decided by stat(), which follows links as the kernel does; it is opened as
  // given.
  if (is_special_file(path)) {
    t.through = true;
    t.resolved = path;
    targets_.push_back(std::move(t));
    return targets_.back();
  }
  t.resolved = resolve_links(path);
  const FileId id = stat_id(t.resolved);
  if (id.exists && S_ISDIR(id.mode))
    throw InputError(fmt::format("{} '{}' is a folder: give a file name", option, path));
  {
    Format named{};
    const std::string ext = named_extension(path);
    if (!ext.empty() && (!format_of_extension("x" + ext, named) || named != format))
      throw InputError(fmt::format("{} '{}': this output is {}; give it a name ending in {}",
                                   option, path, to_string(format), extension(format)));
    const fs::path parent = fs::path(t.resolved).parent_path();
    const std::string dir = parent.empty() ? "." : parent.string();
    const FileId d = stat_id(dir);
    if (!d.exists)
      throw InputError(fmt::format("cannot write '{}': the folder '{}' does not exist", path, dir));
    if (!S_ISDIR(d.mode))
      throw InputError(fmt::format("cannot write '{}': '{}' is not a folder", path, dir));
    if (::access(dir.c_str(), W_OK | X_OK) != 0)
      throw InputError(fmt::format("cannot write '{}': {}", path, std::strerror(errno)));
    const std::string c = comparable(t.resolved);
    const bool is_input =
        std::find(inputs_.begin(), inputs_.end(), c) != inputs_.end() ||
        (id.exists && std::find(input_ids_.begin(), input_ids_.end(),
                                std::make_pair(id.dev, id.ino)) != input_ids_.end());
    if (is_input)
      throw InputError(fmt::format(
          "{} '{}' is one of this run's inputs: refusing to overwrite it; choose another name",
          option, path));
    for (const Target& o : targets_)
      if (!o.is_stdout && !o.through && comparable(o.resolved) == c)
        throw InputError(
            fmt::format("'{}' is named by both {} and {}: give each output its own file", path,
                        o.option, option));
  }
  targets_.push_back(std::move(t));
  return targets_.back();
}

void OutputSet::put(const std::string& path, Format format, std::string bytes,
                    const std::string& option) {
  Target* found = nullptr;
  for (Target& t : targets_)
    if (t.path == path && t.format == format && !t.ready) found = &t;
  Target& t = found ? *found : plan_new(path, format, option);
  t.bytes = std::move(bytes);
  t.ready = true;
}

void OutputSet::commit() {
  std::vector<std::pair<std::string, const Target*>> temps;  // (temporary, target)
  std::vector<int> slots;                                    // theirs in the registry
  auto release = [&] {
    for (int s : slots) release_temp(s);
    slots.clear();
  };
  auto discard = [&] {
    for (const auto& t : temps) ::unlink(t.first.c_str());
    release();
  };
  auto fail = [&](const std::string& path, int err) {
    discard();
    throw InputError(fmt::format("cannot write '{}': {}", path, std::strerror(err)));
  };
  // 1. Every regular target to a temporary file in its folder.
  for (const Target& t : targets_) {
    if (!t.ready || t.through || t.is_stdout) continue;
    const FileId old = stat_id(t.resolved);
    std::string tmp;
    int slot = -1;
    const int fd = open_temp(fs::path(t.resolved), "", tmp, slot);
    if (fd < 0) fail(t.path, errno);
    temps.emplace_back(tmp, &t);
    slots.push_back(slot);
    if (old.exists) (void)::fchmod(fd, old.mode & 07777);  // a replaced file keeps its mode
    const bool ok = write_all(fd, t.bytes);
    const int err = errno;
    if (::close(fd) != 0 || !ok) fail(t.path, ok ? errno : err);
  }
  // 2. Special files and standard output, written through (they cannot be replaced atomically).
  for (const Target& t : targets_) {
    if (!t.ready || !(t.through || t.is_stdout)) continue;
    if (t.fd >= 0) {  // standard output, or another of this process's descriptors
      std::fflush(stdout);
      if (!write_all(t.fd, t.bytes)) {
        if (errno != EPIPE) fail(t.path, errno);
        discard();
        throw OutputClosed("standard output was closed before everything was written");
      }
      continue;
    }
    const int fd = ::open(t.resolved.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) fail(t.path, errno);
    const bool ok = write_all(fd, t.bytes);
    const int err = errno;
    ::close(fd);
    if (!ok) fail(t.path, err);
  }
  // 3. All renames together; a signal now waits until they are done.
  int idle = kIdle;
  if (!g_state.compare_exchange_strong(idle, kRenaming)) await_handler();
  for (std::size_t k = 0; k < temps.size(); ++k) {
    if (::rename(temps[k].first.c_str(), temps[k].second->resolved.c_str()) != 0) {
      const int err = errno;
      for (std::size_t j = k; j < temps.size(); ++j) ::unlink(temps[j].first.c_str());
      release();
      g_state.store(kIdle);
      if (g_pending) ::_exit(128 + g_pending);
      throw InputError(fmt::format("cannot write '{}': {}{}", temps[k].second->path,
                                   std::strerror(err),
                                   k > 0 ? " (the outputs before it were written)" : ""));
    }
  }
  release();
  finish_renames();
  for (Target& t : targets_) t.ready = false, t.bytes.clear();
}

TemporaryFile::TemporaryFile(const std::string& path, Format format, const std::string& option,
                             const std::vector<std::string>& inputs)
    : target_(path) {
  if (path == "-" || descriptor_of(path) >= 0 || is_special_file(path))
    throw InputError(fmt::format(
        "{} '{}': a {} is written to a temporary file and renamed into place, which standard "
        "output, a device or a FIFO cannot take; name a regular file",
        option, path, to_string(format)));
  OutputSet o;
  for (const std::string& in : inputs) o.add_input(in);
  o.plan(path, format, option);
  resolved_ = resolve_links(path);
  const int fd = open_temp(fs::path(resolved_), named_extension(path), temp_, slot_);
  if (fd < 0) throw InputError(fmt::format("cannot write '{}': {}", path, std::strerror(errno)));
  ::close(fd);
}

TemporaryFile::~TemporaryFile() {
  if (committed_ || slot_ < 0) return;
  ::unlink(temp_.c_str());
  release_temp(slot_);
}

void TemporaryFile::commit() {
  if (committed_) return;
  const FileId old = stat_id(resolved_);
  if (old.exists) (void)::chmod(temp_.c_str(), old.mode & 07777);  // keeps its mode
  int idle = kIdle;
  if (!g_state.compare_exchange_strong(idle, kRenaming)) await_handler();
  if (::rename(temp_.c_str(), resolved_.c_str()) != 0) {
    const int err = errno;
    ::unlink(temp_.c_str());
    release_temp(slot_);
    slot_ = -1;
    g_state.store(kIdle);
    if (g_pending) ::_exit(128 + g_pending);
    throw InputError(fmt::format("cannot write '{}': {}", target_, std::strerror(err)));
  }
  release_temp(slot_);
  slot_ = -1;
  committed_ = true;
  finish_renames();
}

void write_output(const std::string& path, Format format, std::string bytes) {
  OutputSet o;
  o.put(path, format, std::move(bytes));
  o.commit();
}

void install_interrupt_handlers() {
  g_stderr_tty = ::isatty(STDERR_FILENO);
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

}  // namespace bbn::io
