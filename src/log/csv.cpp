#include "log/csv.hpp"

#include <array>
#include <charconv>
#include <cstddef>
#include <cstring>
#include <string_view>

#include "model/names.hpp"

namespace exodyad::log {
namespace {

// The per-coordinate column names: a prefix and the model's coordinate token ("q_" "hip_l"),
// joined at compile time so the table stays static and the names cannot drift from the model's.
struct ColumnName {
  char text[24] = {};
};
constexpr std::array<ColumnName, model::kCoordCount> coord_columns(std::string_view prefix) {
  std::array<ColumnName, model::kCoordCount> names{};
  for (int i = 0; i < model::kCoordCount; ++i) {
    const std::string_view token = model::kCoordTokens[static_cast<std::size_t>(i)];
    ColumnName& n = names[static_cast<std::size_t>(i)];
    std::size_t k = 0;
    for (char ch : prefix) n.text[k++] = ch;  // out of bounds fails the compilation
    for (char ch : token) n.text[k++] = ch;
  }
  return names;
}
constexpr auto kQ = coord_columns("q_");
constexpr auto kQd = coord_columns("qd_");
constexpr auto kTauInt = coord_columns("tau_int_");
constexpr auto kTauDes = coord_columns("tau_des_");
constexpr auto kTauMotor = coord_columns("tau_motor_");
constexpr auto kCouplingK = coord_columns("coupling_k_");
constexpr auto kCouplingC = coord_columns("coupling_c_");
constexpr auto kCouplingQ0 = coord_columns("coupling_q0_");

// offsetof on a standard-layout type (static_assert in tick_row.hpp).
#define EXODYAD_COL(name, unit, type, member, required) \
  ColumnSpec { name, unit, FieldType::type, offsetof(TickRow, member), required }
#define EXODYAD_ARR(name, unit, member, i, required)                                       \
  ColumnSpec {                                                                             \
    name, unit, FieldType::F64, offsetof(TickRow, member) + (i) * sizeof(double), required \
  }
#define EXODYAD_Q5(names, unit, member, required)            \
  EXODYAD_ARR(names[0].text, unit, member, 0, required),     \
      EXODYAD_ARR(names[1].text, unit, member, 1, required), \
      EXODYAD_ARR(names[2].text, unit, member, 2, required), \
      EXODYAD_ARR(names[3].text, unit, member, 3, required), \
      EXODYAD_ARR(names[4].text, unit, member, 4, required)
#define EXODYAD_J4(names, unit, member)                   \
  EXODYAD_ARR(names[1].text, unit, member, 0, false),     \
      EXODYAD_ARR(names[2].text, unit, member, 1, false), \
      EXODYAD_ARR(names[3].text, unit, member, 2, false), \
      EXODYAD_ARR(names[4].text, unit, member, 3, false)
#define EXODYAD_XY(prefix, unit, member) \
  EXODYAD_ARR(prefix "x", unit, member, 0, false), EXODYAD_ARR(prefix "y", unit, member, 1, false)

const std::array kColumns{
    EXODYAD_COL("tick", "1", I64, tick, true),
    EXODYAD_COL("time", "s", F64, time, true),
    EXODYAD_COL("exo", "-", Exo, exo, true),
    EXODYAD_COL("trial", "1", I32, trial, true),
    EXODYAD_COL("contact", "-", Contact, contact, false),
    EXODYAD_COL("stance_factor", "1", F64, stance_factor, false),
    EXODYAD_COL("heel_strike", "-", Bool, heel_strike, true),
    EXODYAD_COL("heel_strike_leg", "-", Leg, heel_strike_leg, true),
    EXODYAD_Q5(kQ, "rad", q, true),
    EXODYAD_Q5(kQd, "rad/s", qd, false),
    EXODYAD_Q5(kTauInt, "Nm", tau_int, false),
    EXODYAD_Q5(kTauDes, "Nm", tau_int_desired, false),
    EXODYAD_J4(kTauMotor, "Nm", tau_motor),
    EXODYAD_ARR("foot_force_l", "N", foot_force, 0, false),
    EXODYAD_ARR("foot_force_r", "N", foot_force, 1, false),
    EXODYAD_COL("limits_active", "-", Hex32, limits_active, false),
    EXODYAD_COL("solver_status", "1", I16, solver_status, false),
    EXODYAD_COL("solver_iterations", "1", U16, solver_iterations, false),
    EXODYAD_J4(kCouplingK, "Nm/rad", coupling_k),
    EXODYAD_J4(kCouplingC, "Nm s/rad", coupling_c),
    EXODYAD_J4(kCouplingQ0, "rad", coupling_q0),
    EXODYAD_XY("task_k_", "N/m", task_k),
    EXODYAD_XY("task_c_", "N s/m", task_c),
    EXODYAD_XY("task_r0_", "m", task_r0),
    EXODYAD_COL("task_fade", "1", F64, task_fade, false),
    EXODYAD_COL("passivity_energy", "J", F64, passivity_energy, false),
    EXODYAD_COL("passivity_damping", "Nm s/rad", F64, passivity_damping, false),
    EXODYAD_COL("tank_level", "J", F64, tank_level, false),
    EXODYAD_COL("coupling_flags", "-", Hex32, coupling_flags, false),
    EXODYAD_COL("swing_valid", "-", Bool, swing_valid, false),
    EXODYAD_COL("stance_leg", "-", Leg, stance_leg, false),
    EXODYAD_XY("swing_ankle_", "m", swing_ankle),
    EXODYAD_XY("ankle_l_", "m", ankle_l_from_hip),
    EXODYAD_XY("ankle_r_", "m", ankle_r_from_hip),
};

#undef EXODYAD_COL
#undef EXODYAD_ARR
#undef EXODYAD_Q5
#undef EXODYAD_J4
#undef EXODYAD_XY

using model::kContactTokens;
constexpr std::array<const char* const, 10> kEventColumns{
    "time", "tick", "trial", "exo", "kind", "source", "key", "old_value", "new_value", "text"};

template <typename T>
T& field(TickRow& row, std::size_t offset) {
  return *reinterpret_cast<T*>(reinterpret_cast<char*>(&row) + offset);
}
template <typename T>
const T& field(const TickRow& row, std::size_t offset) {
  return *reinterpret_cast<const T*>(reinterpret_cast<const char*>(&row) + offset);
}

char* put_int(char* p, long long v) { return std::to_chars(p, p + 24, v).ptr; }

char* put_double(char* p, double v) { return std::to_chars(p, p + 32, v).ptr; }

char* put_text(char* p, const char* s) {
  const std::size_t n = std::strlen(s);
  std::memcpy(p, s, n);
  return p + n;
}

// A field of events.csv: quoted if it holds a comma or a quote, quotes doubled.
char* put_quoted(char* p, const char* s) {
  if (std::strpbrk(s, ",\"") == nullptr) return put_text(p, s);
  *p++ = '"';
  for (; *s != 0; ++s) {
    if (*s == '"') *p++ = '"';
    *p++ = *s;
  }
  *p++ = '"';
  return p;
}

template <typename T>
bool parse_int(std::string_view s, T& out) {
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size() && !s.empty();
}

bool parse_double(std::string_view s, double& out) {
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size();
}

std::string bad(const ColumnSpec& c, std::string_view value, const char* expected) {
  std::string v(value.substr(0, 40));
  return "column " + std::string(c.name) + ": '" + v + "' is not " + expected;
}

bool parse_field(const ColumnSpec& c, std::string_view s, TickRow& row, std::string& error) {
  switch (c.type) {
    case FieldType::I64:
      if (parse_int(s, field<std::int64_t>(row, c.offset))) return true;
      error = bad(c, s, "an integer");
      return false;
    case FieldType::I32:
      if (parse_int(s, field<std::int32_t>(row, c.offset))) return true;
      error = bad(c, s, "an integer");
      return false;
    case FieldType::U16:
      if (parse_int(s, field<std::uint16_t>(row, c.offset))) return true;
      error = bad(c, s, "an integer in 0..65535");
      return false;
    case FieldType::I16:
      if (parse_int(s, field<std::int16_t>(row, c.offset))) return true;
      error = bad(c, s, "an integer in -32768..32767");
      return false;
    case FieldType::Exo:
      if (s == "A" || s == "B") {
        field<std::uint8_t>(row, c.offset) = s == "A" ? kExoA : kExoB;
        return true;
      }
      error = bad(c, s, "A or B");
      return false;
    case FieldType::Contact:
      for (std::size_t i = 0; i < kContactTokens.size(); ++i)
        if (s == kContactTokens[i]) {
          field<model::Contact>(row, c.offset) = static_cast<model::Contact>(i);
          return true;
        }
      error = bad(c, s, "flying, left_stance, right_stance or double_stance");
      return false;
    case FieldType::Bool:
      if (s == "0" || s == "1") {
        field<bool>(row, c.offset) = s == "1";
        return true;
      }
      error = bad(c, s, "0 or 1");
      return false;
    case FieldType::Leg:
      for (std::size_t i = 0; i < model::kLegTokens.size(); ++i)
        if (s == model::kLegTokens[i]) {
          field<model::Leg>(row, c.offset) = static_cast<model::Leg>(i);
          return true;
        }
      error = bad(c, s, "L or R");
      return false;
    case FieldType::F64:
      if (parse_double(s, field<double>(row, c.offset))) return true;
      error = bad(c, s, "a number");
      return false;
    case FieldType::Hex32: {
      std::uint32_t v = 0;
      if (s.size() > 2 && s.substr(0, 2) == "0x") {
        const auto [ptr, ec] = std::from_chars(s.data() + 2, s.data() + s.size(), v, 16);
        if (ec == std::errc() && ptr == s.data() + s.size()) {
          field<std::uint32_t>(row, c.offset) = v;
          return true;
        }
      }
      error = bad(c, s, "a hex bitmask (0x...)");
      return false;
    }
  }
  error = "column " + std::string(c.name) + ": unknown type";
  return false;
}

// Splits on ',' into at most max views; returns the number of fields (max + 1 means "more").
std::size_t split_plain(std::string_view line, std::string_view* out, std::size_t max) {
  std::size_t n = 0;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (n == max) return max + 1;
    out[n++] = line.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    if (comma == std::string_view::npos) return n;
    start = comma + 1;
  }
}

}  // namespace

std::span<const ColumnSpec> tick_columns() { return kColumns; }

std::string tick_csv_header() {
  std::string h;
  for (const ColumnSpec& c : kColumns) {
    if (!h.empty()) h += ',';
    h += c.name;
  }
  return h + "\n";
}

const char* contact_token(model::Contact contact) {
  const auto i = static_cast<std::size_t>(contact);
  return i < kContactTokens.size() ? kContactTokens[i] : "flying";
}

std::size_t format_tick_row(const TickRow& row, char* buf) noexcept {
  char* p = buf;
  for (const ColumnSpec& c : kColumns) {
    if (p != buf) *p++ = ',';
    switch (c.type) {
      case FieldType::I64:
        p = put_int(p, field<std::int64_t>(row, c.offset));
        break;
      case FieldType::I32:
        p = put_int(p, field<std::int32_t>(row, c.offset));
        break;
      case FieldType::U16:
        p = put_int(p, field<std::uint16_t>(row, c.offset));
        break;
      case FieldType::I16:
        p = put_int(p, field<std::int16_t>(row, c.offset));
        break;
      case FieldType::Exo:
        *p++ = field<std::uint8_t>(row, c.offset) == kExoA ? 'A' : 'B';
        break;
      case FieldType::Contact:
        p = put_text(p, contact_token(field<model::Contact>(row, c.offset)));
        break;
      case FieldType::Bool:
        *p++ = field<bool>(row, c.offset) ? '1' : '0';
        break;
      case FieldType::Leg:
        p = put_text(p,
                     model::kLegTokens[static_cast<std::size_t>(field<model::Leg>(row, c.offset))]);
        break;
      case FieldType::F64:
        p = put_double(p, field<double>(row, c.offset));
        break;
      case FieldType::Hex32: {
        static constexpr char kHex[] = "0123456789abcdef";
        const std::uint32_t v = field<std::uint32_t>(row, c.offset);
        *p++ = '0';
        *p++ = 'x';
        for (int s = 28; s >= 0; s -= 4) *p++ = kHex[(v >> s) & 15];
        break;
      }
    }
  }
  *p++ = '\n';
  return static_cast<std::size_t>(p - buf);
}

std::optional<TickRowParser> TickRowParser::from_header(std::string_view header,
                                                        std::string& error) {
  if (!header.empty() && header.back() == '\n') header.remove_suffix(1);
  if (!header.empty() && header.back() == '\r') header.remove_suffix(1);
  TickRowParser p;
  std::vector<bool> seen(kColumns.size(), false);
  std::size_t start = 0;
  while (start <= header.size()) {
    std::size_t comma = header.find(',', start);
    if (comma == std::string_view::npos) comma = header.size();
    const std::string_view name = header.substr(start, comma - start);
    int index = -1;
    for (std::size_t i = 0; i < kColumns.size(); ++i)
      if (name == kColumns[i].name) index = static_cast<int>(i);
    if (index >= 0) {
      if (seen[static_cast<std::size_t>(index)]) {
        error = "column '" + std::string(name) + "' appears twice";
        return std::nullopt;
      }
      seen[static_cast<std::size_t>(index)] = true;
    }
    p.map_.push_back(index);
    start = comma + 1;
  }
  for (std::size_t i = 0; i < kColumns.size(); ++i)
    if (kColumns[i].required && !seen[i]) {
      error = "missing column '" + std::string(kColumns[i].name) + "' (not a trial log header?)";
      return std::nullopt;
    }
  return p;
}

bool TickRowParser::parse(std::string_view line, TickRow& row, std::string& error) const {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  std::array<std::string_view, 256> fields;
  const std::size_t max = std::min(map_.size(), fields.size());
  const std::size_t n = split_plain(line, fields.data(), max);
  if (n != map_.size()) {
    error = "expected " + std::to_string(map_.size()) + " fields, found " +
            (n > max ? "more" : std::to_string(n));
    return false;
  }
  row = TickRow{};
  for (std::size_t i = 0; i < n; ++i) {
    if (map_[i] < 0) continue;
    if (!parse_field(kColumns[static_cast<std::size_t>(map_[i])], fields[i], row, error))
      return false;
  }
  return true;
}

std::span<const char* const> event_columns() { return kEventColumns; }

std::string event_csv_header() {
  std::string h;
  for (const char* c : kEventColumns) {
    if (!h.empty()) h += ',';
    h += c;
  }
  return h + "\n";
}

std::size_t format_event(const Event& e, char* buf) noexcept {
  char* p = buf;
  p = put_double(p, e.time);
  *p++ = ',';
  p = put_int(p, e.tick);
  *p++ = ',';
  p = put_int(p, e.trial);
  *p++ = ',';
  if (e.exo == kExoA || e.exo == kExoB) *p++ = e.exo == kExoA ? 'A' : 'B';
  *p++ = ',';
  p = put_text(p, to_string(e.kind));
  *p++ = ',';
  p = put_text(p, to_string(e.source));
  // Fixed arrays are NUL-terminated by copy_text; guard against a caller who filled them raw.
  const auto safe = [](const char* s, std::size_t n, char* tmp) {
    std::memcpy(tmp, s, n);
    tmp[n - 1] = 0;
    return tmp;
  };
  char tmp[sizeof e.text];
  for (const auto& [s, n] :
       {std::pair{e.key, sizeof e.key}, std::pair{e.old_value, sizeof e.old_value},
        std::pair{e.new_value, sizeof e.new_value}, std::pair{e.text, sizeof e.text}}) {
    *p++ = ',';
    p = put_quoted(p, safe(s, n, tmp));
  }
  *p++ = '\n';
  return static_cast<std::size_t>(p - buf);
}

bool split_csv_line(std::string_view line, std::vector<std::string>& fields) {
  fields.clear();
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  std::string cur;
  bool quoted = false;
  bool was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        cur += ch;
      }
    } else if (ch == ',') {
      fields.push_back(std::move(cur));
      cur.clear();
      was_quoted = false;
    } else if (ch == '"' && cur.empty() && !was_quoted) {
      quoted = was_quoted = true;
    } else {
      cur += ch;
    }
  }
  if (quoted) return false;
  fields.push_back(std::move(cur));
  return true;
}

bool parse_event_line(std::string_view line, Event& e, std::string& error) {
  std::vector<std::string> f;
  if (!split_csv_line(line, f)) {
    error = "unbalanced quote";
    return false;
  }
  if (f.size() != kEventColumns.size()) {
    error = "expected " + std::to_string(kEventColumns.size()) + " fields, found " +
            std::to_string(f.size());
    return false;
  }
  e = Event{};
  if (!parse_double(f[0], e.time)) {
    error = "column time: '" + f[0] + "' is not a number";
    return false;
  }
  if (!parse_int(f[1], e.tick) || !parse_int(f[2], e.trial)) {
    error = "columns tick, trial: not integers";
    return false;
  }
  if (f[3] == "A" || f[3] == "B") {
    e.exo = f[3] == "A" ? kExoA : kExoB;
  } else if (!f[3].empty()) {
    error = "column exo: '" + f[3] + "' is not A, B or empty";
    return false;
  }
  const auto kind = event_kind_from_string(f[4]);
  if (!kind) {
    error = "column kind: '" + f[4] + "' is not an event kind";
    return false;
  }
  e.kind = *kind;
  const auto source = param_source_from_string(f[5]);
  if (!source) {
    error = "column source: '" + f[5] + "' is not protocol, repl, operator or empty";
    return false;
  }
  e.source = *source;
  copy_text(e.key, f[6]);
  copy_text(e.old_value, f[7]);
  copy_text(e.new_value, f[8]);
  copy_text(e.text, f[9]);
  return true;
}

}  // namespace exodyad::log
