#pragma once
// The one output layer. Every file bbn writes goes through an OutputSet, so that a run either
// writes all of its outputs or leaves every previous file as it was:
//   - targets are checked before the work starts (plan): the extension matches the format, the
//     target is not a folder, not one of the run's inputs, not named twice, and its folder exists;
//   - the bytes are computed first (put), then commit() writes each regular target to a temporary
//     file in the target's folder and renames them all into place only when every one is ready;
//   - on a failure, or SIGINT / SIGTERM (exit 130 / 143), the temporaries are removed;
//   - a target that exists and is not a regular file (a device such as /dev/null, a FIFO, a
//     socket) is written through in place, never replaced; a symlink is followed to its target
//     (which is replaced, the link kept); "-" is standard output.
// An encoder that writes a file itself (OpenCV's video writer) gets a TemporaryFile instead: the
// same checks, a temporary in the target's folder registered with the same SIGINT / SIGTERM
// cleanup, and a rename into place when it is done.
#include <cstdint>
#include <string>
#include <vector>

namespace bbn::io {

enum class Format { Csv, Svg, Png, Json, Ply, Off, Avi, Mp4, Pfm, Tiff };

/// "CSV", "SVG", … and the extension that goes with each (".csv", …).
std::string to_string(Format f);
std::string extension(Format f);

/// The format a path's extension names, if it names one bbn writes (case-insensitive; ".tif" is
/// TIFF too).
bool format_of_extension(const std::string& path, Format& out);

class OutputSet {
 public:
  /// A file the run reads: no output may be written over it.
  void add_input(const std::string& path);

  /// Checks a target now, before the work: see the file comment. `option` names the flag in
  /// messages ("-o", "--png"). "-" is standard output (one per run; binary formats only when
  /// standard output is not a terminal). Throws InputError.
  void plan(const std::string& path, Format format, const std::string& option);

  /// Adds the bytes of a target (planned now if it was not).
  void put(const std::string& path, Format format, std::string bytes,
           const std::string& option = "output");

  /// Writes every target that was put (see the file comment). Throws InputError naming the target
  /// if one cannot be written. A failure while writing the temporaries (disk full, a folder gone)
  /// leaves every regular target unchanged; a rename failing after others succeeded (the folder
  /// removed in the last instant) leaves the ones before it renamed, and says so.
  void commit();

  /// True when a planned target is standard output (so the command prints nothing else there).
  bool uses_stdout() const { return stdout_planned_; }

 private:
  struct Target {
    std::string path;      // as given
    std::string resolved;  // symlinks followed; empty for standard output
    Format format = Format::Csv;
    std::string option;
    bool through = false;  // an existing special file: written in place
    int fd = -1;           // /dev/stdout, /dev/fd/N: that descriptor
    bool is_stdout = false;
    std::string bytes;
    bool ready = false;
  };
  Target& plan_new(const std::string& path, Format format, const std::string& option);

  std::vector<std::string> inputs_;                                 // resolved
  std::vector<std::pair<std::uint64_t, std::uint64_t>> input_ids_;  // (device, inode)
  std::vector<Target> targets_;
  bool stdout_planned_ = false;
};

/// An existing device, FIFO or socket (links followed): written through, never replaced.
bool is_special_file(const std::string& path);

/// A file written by a library that wants a path to write to (OpenCV's video encoder), under the
/// output layer's rules: the target is checked as OutputSet::plan checks it (with `inputs` as the
/// run's inputs), then an empty temporary `.NAME.bbn-PID-K.tmp.EXT` is created in the target's
/// folder, keeping the target's extension EXT (the encoder picks its container from it), and
/// registered with the SIGINT / SIGTERM cleanup until commit() renames it onto the target or the
/// object is destroyed (which removes it and leaves the target as it was). A target that cannot
/// be replaced by a rename (standard output, a device, a FIFO, a socket, an open descriptor) is
/// refused. Throws InputError.
class TemporaryFile {
 public:
  TemporaryFile(const std::string& path, Format format, const std::string& option,
                const std::vector<std::string>& inputs = {});
  ~TemporaryFile();
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;

  const std::string& path() const { return temp_; }      ///< the temporary: write here
  const std::string& target() const { return target_; }  ///< as given
  /// Renames the temporary onto the target (a replaced file keeps its permissions; a symlink is
  /// followed, the link kept); SIGINT / SIGTERM wait until the rename is done. Throws InputError.
  void commit();
  bool committed() const { return committed_; }

 private:
  std::string target_, resolved_, temp_;
  int slot_ = -1;  // in the signal handler's registry
  bool committed_ = false;
};

/// One output on its own: plan, put and commit.
void write_output(const std::string& path, Format format, std::string bytes);

/// Installs the SIGINT / SIGTERM handlers that remove the temporaries of a commit in progress and
/// exit with 130 / 143 (during the final renames the signal waits until they are done), and
/// ignores SIGPIPE (a closed pipe is reported as a write error instead).
void install_interrupt_handlers();

}  // namespace bbn::io
