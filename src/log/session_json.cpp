// session.json: written by the SessionWriter, read by the report. nlohmann::json (Debian's
// nlohmann-json3-dev) does the syntax; this file maps fields and names the one at fault.
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "log/session_info.hpp"
#include "model/names.hpp"

namespace exodyad::log {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "exodyad-session";

constexpr std::array<const char*, 3> kSpaceNames{"none", "joint", "task"};
constexpr std::array<const char*, 4> kDirectionNames{"bidirectional", "b_follows_a", "a_follows_b",
                                                     "asymmetric"};

std::string iso_utc(std::int64_t unix_ns) {
  const std::time_t seconds = static_cast<std::time_t>(unix_ns / 1000000000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, static_cast<int>((unix_ns / 1000000) % 1000));
  return out;
}

template <std::size_t N>
json array_json(const std::array<double, N>& a) {
  return json(std::vector<double>(a.begin(), a.end()));
}

json gains_json(const CouplingGains& g) {
  return {{"k", array_json(g.k)},           {"c", array_json(g.c)},
          {"q0", array_json(g.q0)},         {"task_k", array_json(g.task_k)},
          {"task_c", array_json(g.task_c)}, {"task_r0", array_json(g.task_r0)}};
}

json trial_json(const TrialRecord& t) {
  const TrialInfo& i = t.info;
  json coupling = {{"space", to_string(i.coupling.space)},
                   {"direction", to_string(i.coupling.direction)},
                   {"gains", gains_json(i.coupling.gains)}};
  if (i.coupling.direction == CouplingDirection::Asymmetric)
    coupling["gains_b"] = gains_json(i.coupling.gains_b);
  return {{"index", i.index},
          {"name", i.name},
          {"description", i.description},
          {"planned_duration", i.planned_duration},
          {"coupling", coupling},
          {"feedback",
           {{"enabled", i.feedback.enabled},
            {"user", i.feedback.user == 0 ? "A" : "B"},
            {"leg", model::kLegTexts[i.feedback.left_leg ? 0 : 1]},
            {"scale_x", i.feedback.scale_x},
            {"scale_y", i.feedback.scale_y}}},
          {"file", t.file},
          {"rows", t.rows},
          {"ended", t.ended},
          {"first_time", t.first_time},
          {"last_time", t.last_time}};
}

json distribution_json(const TimingDistribution& d) {
  return {{"count", d.count},   {"p50", d.p50_us}, {"p99", d.p99_us},
          {"p99_9", d.p999_us}, {"max", d.max_us}, {"counts", d.counts}};
}

json loop_timing_json(const LoopTiming& t) {
  std::vector<double> lower;
  for (int b = 0; b < TimingHistogram::kBins; ++b)
    lower.push_back(TimingHistogram::lower_edge_us(b));
  json j = {{"clock", t.stepped ? "stepped" : "real_time"},
            {"period_us", t.period_us},
            {"ticks", t.ticks},
            {"overruns", t.overruns},
            {"skipped_periods", t.skipped_periods},
            {"sched_fifo", t.sched_fifo},
            {"sched_priority", t.sched_priority},
            {"memory_locked", t.memory_locked},
            {"real_time", t.real_time},
            {"bin_lower_us", lower},
            {"compute_us", distribution_json(t.compute)}};
  if (t.lateness) j["lateness_us"] = distribution_json(*t.lateness);
  return j;
}

// Field access that names the path of the field at fault.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& why) const {
    throw FormatError(source_ + ": " + where + ": " + why);
  }
  const json& field(const json& obj, const std::string& where, const char* key) const {
    if (!obj.is_object()) fail(where, "expected an object");
    const auto it = obj.find(key);
    if (it == obj.end()) fail(where.empty() ? key : where + "." + key, "missing");
    return *it;
  }
  const json* optional(const json& obj, const char* key) const {
    const auto it = obj.find(key);
    return it == obj.end() ? nullptr : &*it;
  }
  double number(const json& v, const std::string& where) const {
    if (!v.is_number()) fail(where, "expected a number");
    return v.get<double>();
  }
  std::string string(const json& v, const std::string& where) const {
    if (!v.is_string()) fail(where, "expected a string");
    return v.get<std::string>();
  }
  bool boolean(const json& v, const std::string& where) const {
    if (!v.is_boolean()) fail(where, "expected true or false");
    return v.get<bool>();
  }
  std::int64_t integer(const json& v, const std::string& where) const {
    if (!v.is_number_integer()) fail(where, "expected an integer");
    return v.get<std::int64_t>();
  }
  template <std::size_t N>
  std::array<double, N> numbers(const json& v, const std::string& where) const {
    if (!v.is_array() || v.size() != N)
      fail(where, "expected an array of " + std::to_string(N) + " numbers");
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i)
      out[i] = number(v[i], where + "[" + std::to_string(i) + "]");
    return out;
  }
  template <std::size_t N>
  std::size_t name(const json& v, const std::string& where,
                   const std::array<const char*, N>& names) const {
    const std::string s = string(v, where);
    for (std::size_t i = 0; i < N; ++i)
      if (s == names[i]) return i;
    std::string list;
    for (const char* n : names) list += std::string(list.empty() ? "" : ", ") + n;
    fail(where, "'" + s + "' is not one of " + list);
  }

  CouplingGains gains(const json& g, const std::string& w) const {
    CouplingGains out;
    out.k = numbers<4>(field(g, w, "k"), w + ".k");
    out.c = numbers<4>(field(g, w, "c"), w + ".c");
    out.q0 = numbers<4>(field(g, w, "q0"), w + ".q0");
    out.task_k = numbers<2>(field(g, w, "task_k"), w + ".task_k");
    out.task_c = numbers<2>(field(g, w, "task_c"), w + ".task_c");
    out.task_r0 = numbers<2>(field(g, w, "task_r0"), w + ".task_r0");
    return out;
  }

  TrialRecord trial(const json& t, const std::string& w) const {
    TrialRecord r;
    TrialInfo& i = r.info;
    i.index = static_cast<int>(integer(field(t, w, "index"), w + ".index"));
    if (i.index <= 0) fail(w + ".index", "must be >= 1");
    i.name = string(field(t, w, "name"), w + ".name");
    if (const json* d = optional(t, "description")) i.description = string(*d, w + ".description");
    i.planned_duration = number(field(t, w, "planned_duration"), w + ".planned_duration");
    const std::string wc = w + ".coupling";
    const json& c = field(t, w, "coupling");
    i.coupling.space =
        static_cast<CouplingSpace>(name(field(c, wc, "space"), wc + ".space", kSpaceNames));
    i.coupling.direction = static_cast<CouplingDirection>(
        name(field(c, wc, "direction"), wc + ".direction", kDirectionNames));
    i.coupling.gains = gains(field(c, wc, "gains"), wc + ".gains");
    if (i.coupling.direction == CouplingDirection::Asymmetric)
      i.coupling.gains_b = gains(field(c, wc, "gains_b"), wc + ".gains_b");
    const std::string wf = w + ".feedback";
    const json& f = field(t, w, "feedback");
    i.feedback.enabled = boolean(field(f, wf, "enabled"), wf + ".enabled");
    i.feedback.user = static_cast<int>(
        name(field(f, wf, "user"), wf + ".user", std::array<const char*, 2>{"A", "B"}));
    i.feedback.left_leg = name(field(f, wf, "leg"), wf + ".leg", model::kLegTexts) == 0;
    i.feedback.scale_x = number(field(f, wf, "scale_x"), wf + ".scale_x");
    i.feedback.scale_y = number(field(f, wf, "scale_y"), wf + ".scale_y");
    r.file = string(field(t, w, "file"), w + ".file");
    if (r.file.empty() || r.file.find('/') != std::string::npos || r.file[0] == '.')
      fail(w + ".file", "'" + r.file + "' is not a file name inside the session folder");
    const std::int64_t rows = integer(field(t, w, "rows"), w + ".rows");
    if (rows < 0) fail(w + ".rows", "must be >= 0");
    r.rows = static_cast<std::uint64_t>(rows);
    r.ended = boolean(field(t, w, "ended"), w + ".ended");
    r.first_time = number(field(t, w, "first_time"), w + ".first_time");
    r.last_time = number(field(t, w, "last_time"), w + ".last_time");
    return r;
  }

  std::uint64_t count(const json& v, const std::string& where) const {
    const std::int64_t n = integer(v, where);
    if (n < 0) fail(where, "must be >= 0");
    return static_cast<std::uint64_t>(n);
  }

  TimingDistribution distribution(const json& d, const std::string& w) const {
    TimingDistribution out;
    out.count = count(field(d, w, "count"), w + ".count");
    out.p50_us = number(field(d, w, "p50"), w + ".p50");
    out.p99_us = number(field(d, w, "p99"), w + ".p99");
    out.p999_us = number(field(d, w, "p99_9"), w + ".p99_9");
    out.max_us = number(field(d, w, "max"), w + ".max");
    const json& c = field(d, w, "counts");
    if (!c.is_array() || c.size() != out.counts.size())
      fail(w + ".counts", "expected an array of " + std::to_string(out.counts.size()) + " counts");
    for (std::size_t b = 0; b < out.counts.size(); ++b)
      out.counts[b] = count(c[b], w + ".counts[" + std::to_string(b) + "]");
    return out;
  }

  LoopTiming loop_timing(const json& t) const {
    const std::string w = "loop_timing";
    LoopTiming out;
    out.stepped = name(field(t, w, "clock"), w + ".clock",
                       std::array<const char*, 2>{"real_time", "stepped"}) == 1;
    out.period_us = number(field(t, w, "period_us"), w + ".period_us");
    out.ticks = count(field(t, w, "ticks"), w + ".ticks");
    out.overruns = count(field(t, w, "overruns"), w + ".overruns");
    out.skipped_periods = count(field(t, w, "skipped_periods"), w + ".skipped_periods");
    out.sched_fifo = boolean(field(t, w, "sched_fifo"), w + ".sched_fifo");
    out.sched_priority =
        static_cast<int>(integer(field(t, w, "sched_priority"), w + ".sched_priority"));
    out.memory_locked = boolean(field(t, w, "memory_locked"), w + ".memory_locked");
    out.real_time = string(field(t, w, "real_time"), w + ".real_time");
    out.compute = distribution(field(t, w, "compute_us"), w + ".compute_us");
    if (const json* l = optional(t, "lateness_us"))
      out.lateness = distribution(*l, w + ".lateness_us");
    return out;
  }

 private:
  std::string source_;
};

}  // namespace

const char* to_string(CouplingSpace space) {
  const auto i = static_cast<std::size_t>(space);
  return i < kSpaceNames.size() ? kSpaceNames[i] : "?";
}

const char* to_string(CouplingDirection direction) {
  const auto i = static_cast<std::size_t>(direction);
  return i < kDirectionNames.size() ? kDirectionNames[i] : "?";
}

bool CouplingDescription::coupled() const {
  if (space == CouplingSpace::None) return false;
  const auto any = [this](const CouplingGains& g) {
    bool joint = false, task = false;
    for (int j = 0; j < 4; ++j) joint = joint || g.k[j] != 0 || g.c[j] != 0;
    for (int j = 0; j < 2; ++j) task = task || g.task_k[j] != 0 || g.task_c[j] != 0;
    return space == CouplingSpace::Joint ? joint : task;
  };
  return any(gains) || (direction == CouplingDirection::Asymmetric && any(gains_b));
}

std::string trial_file_name(int index, std::string_view name) {
  std::string clean;
  for (const char ch : name) {
    if (clean.size() >= 40) break;
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '_' || ch == '-';
    clean += ok ? ch : '_';
  }
  char prefix[32];
  std::snprintf(prefix, sizeof prefix, "trial_%02d", index);
  return std::string(prefix) + (clean.empty() ? "" : "_" + clean) + ".csv";
}

std::string json_safe_text(std::string_view text) {
  // Well-formed UTF-8 (the Unicode standard's table of byte sequences): no overlong forms, no
  // surrogates, nothing above U+10FFFF.
  const auto in = [&](std::size_t i, unsigned lo, unsigned hi) {
    if (i >= text.size()) return false;
    const auto c = static_cast<unsigned char>(text[i]);
    return c >= lo && c <= hi;
  };
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    std::size_t n = 0;
    if (c < 0x80) {
      n = 1;
    } else if (c >= 0xC2 && c <= 0xDF) {
      n = in(i + 1, 0x80, 0xBF) ? 2 : 0;
    } else if (c >= 0xE0 && c <= 0xEF) {
      const unsigned lo = c == 0xE0 ? 0xA0 : 0x80, hi = c == 0xED ? 0x9F : 0xBF;
      n = in(i + 1, lo, hi) && in(i + 2, 0x80, 0xBF) ? 3 : 0;
    } else if (c >= 0xF0 && c <= 0xF4) {
      const unsigned lo = c == 0xF0 ? 0x90 : 0x80, hi = c == 0xF4 ? 0x8F : 0xBF;
      n = in(i + 1, lo, hi) && in(i + 2, 0x80, 0xBF) && in(i + 3, 0x80, 0xBF) ? 4 : 0;
    }
    if (n == 0) {
      out += "\xEF\xBF\xBD";
      ++i;
    } else {
      out.append(text.substr(i, n));
      i += n;
    }
  }
  return out;
}

std::string to_json(const SessionFile& s) {
  const SessionInfo& i = s.info;
  json includes = json::array();
  for (const IncludedFile& f : s.includes)
    includes.push_back({{"path", f.path}, {"sha256", f.sha256}, {"source", f.source}});
  json trials = json::array();
  for (const TrialRecord& t : s.trials) trials.push_back(trial_json(t));
  json users = json::array();
  for (std::size_t u = 0; u < i.users.size(); ++u)
    users.push_back(
        {{"exo", u == 0 ? "A" : "B"}, {"id", i.users[u].id}, {"profile", i.users[u].profile}});
  json doc = {
      {"format", kFormat},
      {"format_version", s.format_version},
      {"software_version", i.software_version},
      {"start_time", iso_utc(i.start_unix_ns)},
      {"start_unix_ns", i.start_unix_ns},
      {"rate_hz", i.rate_hz},
      {"protocol",
       {{"name", i.protocol_name},
        {"path", i.protocol_path},
        {"sha256", s.protocol_sha256},
        {"source", i.protocol_source},
        {"includes", includes}}},
      {"hardware", {{"name", i.hardware_name}, {"description", i.hardware_description}}},
      {"users", users},
      {"trials", trials},
      {"end",
       {{"closed", s.end.closed},
        {"rows_written", s.end.rows_written},
        {"rows_dropped", s.end.rows_dropped},
        {"events_dropped", s.end.events_dropped},
        {"failure", s.end.failure}}},
  };
  if (s.loop_timing) doc["loop_timing"] = loop_timing_json(*s.loop_timing);
  // JSON is UTF-8. The inputs recorded here are checked where they are read; what is left (a
  // failure message quoting a path, say) must not keep the session from being closed, so a byte
  // that is not UTF-8 becomes U+FFFD instead of an exception.
  return doc.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

SessionFile parse_session_json(std::string_view text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    // e.what() says "[json.exception.parse_error.101] parse error at line 3, column 5: ..."
    std::string what = e.what();
    const auto at = what.find("at line ");
    throw FormatError(source + ": " + (at == std::string::npos ? what : what.substr(at)));
  }
  const Reader r(source);
  if (r.string(r.field(doc, "", "format"), "format") != kFormat)
    r.fail("format", "not an exodyad session file (expected \"" + std::string(kFormat) + "\")");
  SessionFile s;
  s.format_version =
      static_cast<int>(r.integer(r.field(doc, "", "format_version"), "format_version"));
  if (s.format_version != 1)
    r.fail("format_version", std::to_string(s.format_version) + " is not supported (1 is)");
  SessionInfo& i = s.info;
  i.software_version = r.string(r.field(doc, "", "software_version"), "software_version");
  i.start_unix_ns = r.integer(r.field(doc, "", "start_unix_ns"), "start_unix_ns");
  i.rate_hz = r.number(r.field(doc, "", "rate_hz"), "rate_hz");
  const json& p = r.field(doc, "", "protocol");
  i.protocol_name = r.string(r.field(p, "protocol", "name"), "protocol.name");
  i.protocol_path = r.string(r.field(p, "protocol", "path"), "protocol.path");
  i.protocol_source = r.string(r.field(p, "protocol", "source"), "protocol.source");
  s.protocol_sha256 = r.string(r.field(p, "protocol", "sha256"), "protocol.sha256");
  // Absent in folders written before includes were recorded.
  if (const json* inc = r.optional(p, "includes")) {
    if (!inc->is_array()) r.fail("protocol.includes", "expected an array");
    for (std::size_t n = 0; n < inc->size(); ++n) {
      const std::string w = "protocol.includes[" + std::to_string(n) + "]";
      const json& f = (*inc)[n];
      s.includes.push_back({r.string(r.field(f, w, "path"), w + ".path"),
                            r.string(r.field(f, w, "source"), w + ".source"),
                            r.string(r.field(f, w, "sha256"), w + ".sha256")});
    }
  }
  const json& h = r.field(doc, "", "hardware");
  i.hardware_name = r.string(r.field(h, "hardware", "name"), "hardware.name");
  i.hardware_description = r.string(r.field(h, "hardware", "description"), "hardware.description");
  const json& users = r.field(doc, "", "users");
  if (!users.is_array() || users.size() != 2) r.fail("users", "expected an array of 2 users");
  for (std::size_t u = 0; u < 2; ++u) {
    const std::string w = "users[" + std::to_string(u) + "]";
    i.users[u].id = r.string(r.field(users[u], w, "id"), w + ".id");
    i.users[u].profile = r.string(r.field(users[u], w, "profile"), w + ".profile");
  }
  const json& trials = r.field(doc, "", "trials");
  if (!trials.is_array()) r.fail("trials", "expected an array");
  for (std::size_t t = 0; t < trials.size(); ++t)
    s.trials.push_back(r.trial(trials[t], "trials[" + std::to_string(t) + "]"));
  if (const json* e = r.optional(doc, "end")) {
    s.end.closed = r.boolean(r.field(*e, "end", "closed"), "end.closed");
    s.end.rows_written = static_cast<std::uint64_t>(
        r.integer(r.field(*e, "end", "rows_written"), "end.rows_written"));
    s.end.rows_dropped = static_cast<std::uint64_t>(
        r.integer(r.field(*e, "end", "rows_dropped"), "end.rows_dropped"));
    s.end.events_dropped = static_cast<std::uint64_t>(
        r.integer(r.field(*e, "end", "events_dropped"), "end.events_dropped"));
    s.end.failure = r.string(r.field(*e, "end", "failure"), "end.failure");
  }
  if (const json* t = r.optional(doc, "loop_timing")) s.loop_timing = r.loop_timing(*t);
  return s;
}

SessionFile read_session_json(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FormatError(file.string() + ": cannot be read");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_session_json(ss.str(), file.string());
}

}  // namespace exodyad::log
