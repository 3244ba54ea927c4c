#pragma once
// The session folder writer. The real-time loop pushes TickRows and Events into two lock-free
// SPSC rings (push never blocks, never allocates); a writer thread drains them into
//   <folder>/session.json            session and trial descriptions (rewritten atomically)
//   <folder>/trial_NN_<name>.csv     one line per tick and exo of trial NN (log/csv.hpp)
//   <folder>/idle.csv                rows pushed between trials (trial = 0), if any
//   <folder>/events.csv              one line per Event
// It writes whole lines only, hands its buffers to the kernel at least every flush_interval and
// at every trial end (with fdatasync unless disabled), so a crash loses at most the last
// interval and leaves every CSV valid up to its last complete line.
//
// Use (the engine):
//   auto writer = SessionWriter::create(config);           // setup; throws LogError
//   writer->begin_trial(info);                             // script/engine thread, before the
//                                                          // first row of that trial
//   writer->push(make_event(EventKind::TrialStart, t, tick, info.index));   // real-time loop
//   writer->push(row_a); writer->push(row_b);              // every tick, row.trial = info.index
//   writer->push(make_event(EventKind::TrialEnd, t, tick, info.index));     // file flushed+closed
//   if (writer->failed() || writer->overflowed()) ...      // poll each tick: stop the session
//   writer->close();                                       // end: drain, flush, final JSON
// Failures (disk full, folder unwritable, a row of a trial nobody began) set a sticky failed()
// flag and failure_message() ("path: write: No space left on device"); the engine must then stop
// the session. The writer keeps draining: rows that arrive after the failure are discarded
// (counted as dropped), the events still go to events.csv and session.json records the failure.
// For a full disk it holds some space from create() on (FileSystem::reserve) and gives it back
// at the failure, so those last records fit.
//
// The folder is locked (session.lock, log/lock_file.hpp) from create() to close(): a second
// writer on it is refused, naming the first one's pid.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "log/event.hpp"
#include "log/file_system.hpp"
#include "log/session_info.hpp"
#include "log/spsc_ring.hpp"
#include "log/tick_row.hpp"

namespace exodyad::log {

// The session folder cannot be set up (message names the path and the reason).
class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SessionConfig {
  // protocol_source may be left empty: it is then read from protocol_path. start_unix_ns = 0:
  // the writer takes the wall clock at create().
  SessionInfo info;
  // --out DIR: exactly this folder (created if needed; refused if it holds a session.json or
  // another writer holds its lock).
  // Empty: <sessions_root>/<YYYY-MM-DD_HHMMSS>_<protocol_name>/ (local time; _2, _3, ... added
  // if taken).
  std::filesystem::path out_dir;
  std::filesystem::path sessions_root = "sessions";
  // 8192 rows = 12.3 s of 333 Hz x 2 exos (~4 MB); the writer normally drains every 10 ms.
  std::size_t row_capacity = std::size_t{1} << 13;
  std::size_t event_capacity = std::size_t{1} << 10;
  std::chrono::milliseconds flush_interval{1000};
  std::chrono::milliseconds poll_interval{10};
  bool sync_on_flush = true;       // fdatasync at each flush (survives power loss too)
  std::shared_ptr<FileSystem> fs;  // null: POSIX
};

class SessionWriter {
 public:
  static std::unique_ptr<SessionWriter> create(SessionConfig config);
  ~SessionWriter();  // close()
  SessionWriter(const SessionWriter&) = delete;
  SessionWriter& operator=(const SessionWriter&) = delete;

  const std::filesystem::path& directory() const { return dir_; }

  // Not real-time (allocates, locks). Registers a trial; its rows (row.trial == info.index)
  // may be pushed from now on. Throws std::invalid_argument for index < 1 or a repeated index.
  void begin_trial(const TrialInfo& info);

  // Not real-time. A file the protocol included (path as displayed, the text loaded): recorded
  // in session.json with its SHA-256, once per path and content. Bytes that are not UTF-8 are
  // stored as U+FFFD (the hash stays the file's).
  void record_include(const std::string& path, const std::string& source);

  // Not real-time. The loop's timing (once the loop has stopped), kept in session.json.
  void record_loop_timing(const LoopTiming& timing);

  // Real-time loop only (single producer for each ring). False: ring full, item dropped, counted.
  bool push(const TickRow& row) noexcept { return rows_.push(row); }
  bool push(const Event& event) noexcept { return events_.push(event); }

  // Health, any thread, lock-free.
  bool failed() const noexcept { return failed_.load(std::memory_order_acquire); }
  bool overflowed() const noexcept { return rows_.overflowed() || events_.overflowed(); }
  std::uint64_t dropped_rows() const noexcept { return rows_.dropped(); }
  std::uint64_t rows_written() const noexcept { return rows_written_.load(); }
  std::string failure_message() const;  // not real-time; empty while healthy

  // Not real-time: waits until everything pushed before the call is written and handed to the
  // kernel (and synced). False on timeout or failure.
  bool flush(std::chrono::milliseconds timeout = std::chrono::seconds(10));
  // Drains everything, closes every file, writes the final session.json, joins the thread.
  // Idempotent. False if the writer failed at any point.
  bool close();

 private:
  struct OpenFile {
    int trial = 0;  // 0: idle.csv, -1: events.csv
    std::filesystem::path path;
    std::unique_ptr<OutputFile> file;
    std::string buffer;
    std::uint64_t rows = 0;     // in the file and its buffer
    std::uint64_t pending = 0;  // of them, in the buffer only
    double first_time = 0, last_time = 0, written_last_time = 0;
    bool broken = false;  // a write to it failed: it keeps what it had, its buffer is lost
  };

  SessionWriter(SessionConfig config, std::filesystem::path dir);
  void run();
  void process();
  void route(const TickRow& row);
  OpenFile* open_trial(int trial);
  void write_out(OpenFile& f, bool sync);
  void close_trial(int trial);
  void flush_all(bool sync);
  std::string json_text(bool final);
  void write_json(bool final);
  void fail(const std::string& message);
  void update_record(const OpenFile& f, bool ended);  // with mutex_ held

  SessionConfig config_;
  std::filesystem::path dir_;
  std::shared_ptr<FileSystem> fs_;
  SpscRing<TickRow> rows_;
  SpscRing<Event> events_;

  // Shared with other threads under mutex_.
  mutable std::mutex mutex_;
  std::condition_variable wake_, flushed_;
  SessionFile session_;
  bool stop_ = false;
  bool json_dirty_ = false;
  std::uint64_t flush_requested_ = 0, flush_done_ = 0;
  std::string failure_;
  std::atomic<bool> failed_{false};
  std::atomic<std::uint64_t> rows_written_{0};

  // Writer thread only.
  std::vector<std::unique_ptr<OpenFile>> open_;
  OpenFile* last_ = nullptr;
  std::unique_ptr<OpenFile> events_file_;
  std::vector<TickRow> row_batch_;
  std::vector<Event> event_batch_;
  std::uint64_t rows_discarded_ = 0;
  std::unique_ptr<FileSystem::Reserve> reserve_;  // until a failure or close()
  std::thread thread_;
  bool closed_ = false;
  std::unique_ptr<LockFile> lock_;  // the folder's session.lock, until close()
};

}  // namespace exodyad::log
