#include "log/session_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <ctime>
#include <fstream>
#include <sstream>

#include "log/csv.hpp"
#include "log/sha256.hpp"

namespace exodyad::log {
namespace {

constexpr std::size_t kWriteOutBytes = 64 * 1024;  // hand a file's buffer over beyond this
constexpr std::size_t kRowBatch = 512;
constexpr const char* kLockFileName = "session.lock";
// Held back for a full disk: the events of the last seconds (at most kWriteOutBytes), the last
// session.json written beside the previous one (counted in create()), and a margin for trials
// the session.json adds.
constexpr std::uint64_t kReserveBytes = 256 * 1024;

std::string folder_name(std::int64_t unix_ns, const std::string& protocol) {
  const std::time_t seconds = static_cast<std::time_t>(unix_ns / 1000000000);
  std::tm tm{};
  localtime_r(&seconds, &tm);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d_%H%M%S", &tm);
  // Same reduction as trial file names: no separators or dots from a protocol name.
  std::string clean = trial_file_name(0, protocol.empty() ? "session" : protocol);
  clean = clean.substr(std::string("trial_00_").size());
  clean.resize(clean.size() - 4);  // ".csv"
  return std::string(date) + "_" + clean;
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LogError(path.string() + ": cannot read the protocol file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

std::unique_ptr<SessionWriter> SessionWriter::create(SessionConfig config) {
  if (!config.fs) config.fs = posix_file_system();
  if (config.flush_interval.count() <= 0 || config.poll_interval.count() <= 0)
    throw std::invalid_argument("SessionConfig: flush_interval and poll_interval must be > 0");
  SessionInfo& info = config.info;
  if (info.start_unix_ns == 0)
    info.start_unix_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::system_clock::now().time_since_epoch())
                             .count();
  if (info.protocol_source.empty() && !info.protocol_path.empty())
    info.protocol_source = read_file(info.protocol_path);

  // The folder is locked before anything is written into it and while the writer lives: two
  // runs on one folder would interleave their rows (and, on real exos, be two masters).
  FileSystem& fs = *config.fs;
  const bool chosen = !config.out_dir.empty();
  const std::filesystem::path base =
      chosen ? config.out_dir
             : config.sessions_root / folder_name(info.start_unix_ns, info.protocol_name);
  const auto already_used = [](const std::filesystem::path& d) {
    return LogError(d.string() + ": already holds a session (session.json); choose another folder");
  };
  std::filesystem::path dir;
  std::unique_ptr<LockFile> lock;
  for (int n = 1;; ++n) {
    dir = n == 1 ? base : std::filesystem::path(base.string() + "_" + std::to_string(n));
    if (!chosen && fs.exists(dir)) continue;
    // A folder another run still writes is named as such (its lock is held), a finished one is
    // refused without anything written into it.
    if (chosen && fs.exists(dir / "session.json") && !fs.exists(dir / kLockFileName))
      throw already_used(dir);
    if (const int err = fs.create_directories(dir))
      throw LogError(io_error(dir, "cannot create the session folder", err));
    pid_t holder = 0;
    if (const int err = fs.lock(dir / kLockFileName, lock, holder)) {
      if (err != EWOULDBLOCK) throw LogError(io_error(dir / kLockFileName, "cannot lock", err));
      if (!chosen) continue;  // another run took this name a moment ago
      throw LogError(dir.string() + ": in use by another exodyad run" + pid_note(holder) +
                     "; choose another folder");
    }
    if (!fs.exists(dir / "session.json")) break;
    lock.reset();  // a run that held it a moment ago, and ended
    if (chosen) throw already_used(dir);
  }
  std::unique_ptr<SessionWriter> w(new SessionWriter(std::move(config), std::move(dir)));
  w->lock_ = std::move(lock);
  const std::uint64_t reserve = kReserveBytes + 2 * w->json_text(false).size();
  if (const int err = w->fs_->reserve(w->dir_, reserve, w->reserve_))
    throw LogError(io_error(
        w->dir_,
        "cannot reserve " + std::to_string(reserve / 1024) + " KiB for the session's last records",
        err));
  // Set up synchronously, so an unwritable folder is reported before the session starts.
  auto events = std::make_unique<OpenFile>();
  events->trial = -1;
  events->path = w->dir_ / "events.csv";
  if (const int err = w->fs_->open_for_writing(events->path, events->file))
    throw LogError(io_error(events->path, "cannot create", err));
  events->buffer = event_csv_header();
  w->events_file_ = std::move(events);
  w->write_out(*w->events_file_, false);
  w->write_json(false);
  if (w->failed()) throw LogError(w->failure_message());
  w->thread_ = std::thread([raw = w.get()] { raw->run(); });
  return w;
}

SessionWriter::SessionWriter(SessionConfig config, std::filesystem::path dir)
    : config_(std::move(config)),
      dir_(std::move(dir)),
      fs_(config_.fs),
      rows_(config_.row_capacity),
      events_(config_.event_capacity) {
  session_.info = config_.info;
  session_.protocol_sha256 = sha256_hex(config_.info.protocol_source);
  row_batch_.resize(kRowBatch);
  event_batch_.resize(config_.event_capacity);
}

SessionWriter::~SessionWriter() { close(); }

void SessionWriter::begin_trial(const TrialInfo& info) {
  if (info.index < 1)
    throw std::invalid_argument("begin_trial: trial index must be >= 1, got " +
                                std::to_string(info.index));
  std::lock_guard lock(mutex_);
  for (const TrialRecord& t : session_.trials)
    if (t.info.index == info.index)
      throw std::invalid_argument("begin_trial: trial " + std::to_string(info.index) +
                                  " was already begun ('" + t.info.name + "')");
  TrialRecord r;
  r.info = info;
  // session.json is written on the writer thread, where a string that is not UTF-8 would be
  // an exception nobody catches.
  r.info.name = json_safe_text(info.name);
  r.info.description = json_safe_text(info.description);
  r.file = trial_file_name(info.index, info.name);
  session_.trials.push_back(std::move(r));
  json_dirty_ = true;
}

void SessionWriter::record_include(const std::string& path, const std::string& source) {
  // A JSON string holds UTF-8 only: a file that is not keeps the hash of its bytes, so that
  // the report tells that the stored text differs.
  IncludedFile f{json_safe_text(path), json_safe_text(source), sha256_hex(source)};
  std::lock_guard lock(mutex_);
  for (const IncludedFile& known : session_.includes)
    if (known.path == f.path && known.sha256 == f.sha256) return;
  session_.includes.push_back(std::move(f));
  json_dirty_ = true;
}

void SessionWriter::record_loop_timing(const LoopTiming& timing) {
  std::lock_guard lock(mutex_);
  session_.loop_timing = timing;
  json_dirty_ = true;
}

std::string SessionWriter::failure_message() const {
  std::lock_guard lock(mutex_);
  return failure_;
}

void SessionWriter::fail(const std::string& message) {
  {
    std::lock_guard lock(mutex_);
    if (failed_.load()) return;
    failure_ = message;
    json_dirty_ = true;  // session.json says why the session stopped, as soon as it can
    failed_.store(true, std::memory_order_release);
  }
  // The disk may be full: give back the space held for the events and the session.json that
  // record the failure.
  reserve_.reset();
}

bool SessionWriter::flush(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (closed_) return !failed();
  const std::uint64_t ticket = ++flush_requested_;
  wake_.notify_all();
  const bool done =
      flushed_.wait_for(lock, timeout, [&] { return flush_done_ >= ticket || stop_; });
  return done && !failed();
}

bool SessionWriter::close() {
  {
    std::lock_guard lock(mutex_);
    if (closed_) return !failed();
    closed_ = true;
    stop_ = true;
    wake_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
  reserve_.reset();
  lock_.reset();  // the folder is complete: another run may see it (and refuse it)
  return !failed();
}

void SessionWriter::run() {
  auto last_flush = std::chrono::steady_clock::now();
  while (true) {
    bool stop = false;
    std::uint64_t ticket = 0;
    {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, config_.poll_interval,
                     [&] { return stop_ || flush_requested_ > flush_done_; });
      stop = stop_;
      ticket = flush_requested_;
    }
    process();
    const auto now = std::chrono::steady_clock::now();
    if (stop || ticket > flush_done_ || now - last_flush >= config_.flush_interval) {
      flush_all(config_.sync_on_flush);
      last_flush = now;
    }
    bool dirty = false;
    {
      std::lock_guard lock(mutex_);
      dirty = json_dirty_;
    }
    if (dirty && !stop) write_json(false);
    if (stop) {
      for (auto& f : open_) write_out(*f, config_.sync_on_flush);
      {
        std::lock_guard lock(mutex_);
        for (auto& f : open_) update_record(*f, false);
      }
      for (auto& f : open_)
        if (f->file) f->file->close();
      open_.clear();
      last_ = nullptr;
      if (events_file_->file) {
        write_out(*events_file_, config_.sync_on_flush);
        events_file_->file->close();
      }
      write_json(true);
    }
    {
      std::lock_guard lock(mutex_);
      flush_done_ = std::max(flush_done_, ticket);
      flushed_.notify_all();
    }
    if (stop) return;
  }
}

void SessionWriter::process() {
  // Events first, then rows: the loop pushes a trial's rows before its TrialEnd event, so once
  // the event is seen, draining the row ring gets every row of that trial (release/acquire on
  // each ring's tail orders them).
  const std::size_t n_events = events_.pop_bulk(event_batch_.data(), event_batch_.size());
  while (true) {
    const std::size_t n = rows_.pop_bulk(row_batch_.data(), row_batch_.size());
    for (std::size_t i = 0; i < n; ++i) route(row_batch_[i]);
    if (n < row_batch_.size()) break;
  }
  char line[kMaxEventLine];
  for (std::size_t i = 0; i < n_events; ++i) {
    const Event& e = event_batch_[i];
    if (!events_file_->broken) events_file_->buffer.append(line, format_event(e, line));
    if (e.kind == EventKind::TrialEnd) close_trial(e.trial);
  }
  if (events_file_->buffer.size() >= kWriteOutBytes) write_out(*events_file_, false);
}

void SessionWriter::route(const TickRow& row) {
  if (failed()) {
    ++rows_discarded_;
    return;
  }
  OpenFile* f = (last_ != nullptr && last_->trial == row.trial) ? last_ : nullptr;
  if (f == nullptr) {
    for (auto& o : open_)
      if (o->trial == row.trial) f = o.get();
    if (f == nullptr) f = open_trial(row.trial);
    if (f == nullptr) {
      ++rows_discarded_;
      return;
    }
    last_ = f;
  }
  char line[kMaxTickLine];
  f->buffer.append(line, format_tick_row(row, line));
  if (f->rows == 0) f->first_time = row.time;
  f->last_time = row.time;
  ++f->rows;
  ++f->pending;
  rows_written_.fetch_add(1, std::memory_order_relaxed);
  if (f->buffer.size() >= kWriteOutBytes) write_out(*f, false);
}

SessionWriter::OpenFile* SessionWriter::open_trial(int trial) {
  auto f = std::make_unique<OpenFile>();
  f->trial = trial;
  std::string why;
  if (trial == 0) {
    f->path = dir_ / "idle.csv";
  } else {
    std::lock_guard lock(mutex_);
    const TrialRecord* rec = nullptr;
    for (const TrialRecord& t : session_.trials)
      if (t.info.index == trial) rec = &t;
    if (rec == nullptr || rec->ended) {
      why = "log: a row of trial " + std::to_string(trial) +
            (rec == nullptr ? " arrived before begin_trial(" + std::to_string(trial) + ")"
                            : " arrived after its trial_end event");
    } else {
      f->path = dir_ / rec->file;
    }
  }
  if (!why.empty()) {
    fail(why);
    return nullptr;
  }
  if (const int err = fs_->open_for_writing(f->path, f->file)) {
    fail(io_error(f->path, "cannot create", err));
    return nullptr;
  }
  f->buffer = tick_csv_header();
  f->buffer.reserve(2 * kWriteOutBytes);
  open_.push_back(std::move(f));
  return open_.back().get();
}

void SessionWriter::write_out(OpenFile& f, bool sync) {
  // After another file failed, this one still gets what it holds: the session stops, but what
  // was recorded up to then (events, rows) is kept wherever the disk takes it.
  if (f.broken || !f.file) {
    f.buffer.clear();
    return;
  }
  if (!f.buffer.empty()) {
    const int err = f.file->write_all(f.buffer);
    f.buffer.clear();
    if (err != 0) {
      // The file holds none of the buffer (write_all cut it back): the rows it held count as
      // dropped, not written, so session.json agrees with the CSV.
      f.rows -= f.pending;
      rows_written_.fetch_sub(f.pending);
      rows_discarded_ += f.pending;
      f.pending = 0;
      f.last_time = f.written_last_time;
      if (f.rows == 0) f.first_time = 0;
      f.broken = true;
      fail(io_error(f.path, "write", err));
      return;
    }
    f.pending = 0;
    f.written_last_time = f.last_time;
  }
  if (sync)
    if (const int err = f.file->sync()) {
      f.broken = true;
      fail(io_error(f.path, "sync", err));
    }
}

void SessionWriter::update_record(const OpenFile& f, bool ended) {
  for (TrialRecord& t : session_.trials)
    if (t.info.index == f.trial) {
      t.rows = f.rows;
      t.first_time = f.first_time;
      t.last_time = f.last_time;
      t.ended = t.ended || ended;
    }
}

void SessionWriter::close_trial(int trial) {
  auto it = std::find_if(open_.begin(), open_.end(),
                         [&](const auto& f) { return f->trial == trial && trial > 0; });
  if (it == open_.end()) {
    // A trial without rows still ends: mark it, so later rows of it are refused.
    std::lock_guard lock(mutex_);
    for (TrialRecord& t : session_.trials)
      if (t.info.index == trial) t.ended = true;
    json_dirty_ = true;
    return;
  }
  OpenFile& f = **it;
  write_out(f, config_.sync_on_flush);
  if (f.file)
    if (const int err = f.file->close(); err != 0 && !failed())
      fail(io_error(f.path, "close", err));
  {
    std::lock_guard lock(mutex_);
    update_record(f, true);
    json_dirty_ = true;
  }
  if (last_ == it->get()) last_ = nullptr;
  open_.erase(it);
  // The events written so far (this trial_end included) go out with the trial.
  write_out(*events_file_, config_.sync_on_flush);
}

void SessionWriter::flush_all(bool sync) {
  for (auto& f : open_) write_out(*f, sync);
  write_out(*events_file_, sync);
}

std::string SessionWriter::json_text(bool final) {
  std::lock_guard lock(mutex_);
  for (const auto& f : open_) update_record(*f, false);
  session_.end.closed = final;
  session_.end.rows_written = rows_written_.load();
  session_.end.rows_dropped = rows_.dropped() + rows_discarded_;
  session_.end.events_dropped = events_.dropped();
  session_.end.failure = failure_;
  json_dirty_ = false;
  return to_json(session_);
}

void SessionWriter::write_json(bool final) {
  const std::string text = json_text(final);
  // Write a temporary file and rename it over the old one: a reader (or a crash) sees either the
  // previous complete session.json or the new one.
  const std::filesystem::path tmp = dir_ / "session.json.tmp";
  const std::filesystem::path path = dir_ / "session.json";
  std::unique_ptr<OutputFile> out;
  int err = fs_->open_for_writing(tmp, out);
  if (err == 0) err = out->write_all(text);
  if (err == 0 && config_.sync_on_flush) err = out->sync();
  if (out) {
    const int close_err = out->close();
    if (err == 0) err = close_err;
  }
  if (err != 0) {
    if (out) (void)fs_->remove(tmp);
    fail(io_error(tmp, "write", err));
    return;
  }
  if (const int e = fs_->rename(tmp, path)) {
    (void)fs_->remove(tmp);
    fail(io_error(path, "rename", e));
  }
}

}  // namespace exodyad::log
