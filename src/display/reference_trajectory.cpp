#include "display/reference_trajectory.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "model/names.hpp"

namespace exodyad::display {
namespace {

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

[[noreturn]] void fail_at(const std::string& name, int line, const std::string& what) {
  throw ReferenceError(name + ":" + std::to_string(line) + ": " + what);
}

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// Checks one sample (as a row of a file: `where` is "name:line" or "name: sample i").
void check_sample(const ReferenceSample& s, const ReferenceSample* previous,
                  const std::string& where) {
  const auto fail = [&](const std::string& what) { throw ReferenceError(where + ": " + what); };
  if (!std::isfinite(s.phase) || s.phase < 0 || s.phase >= 1) {
    fail("phase must be in [0, 1) (got " + number_text(s.phase) + ")");
  }
  if (previous != nullptr && !(s.phase > previous->phase)) {
    fail("phase must increase (" + number_text(s.phase) + " after " + number_text(previous->phase) +
         ")");
  }
  for (int k = 0; k < 2; ++k) {
    if (!std::isfinite(s.ankle[k]) || std::abs(s.ankle[k]) > ReferenceTrajectory::kMaxCoordinate) {
      fail(std::string(k == 0 ? "x" : "y") + " must be a finite number within +-" +
           number_text(ReferenceTrajectory::kMaxCoordinate) + " m (got " + number_text(s.ankle[k]) +
           ")");
    }
  }
  if (s.ankle.norm() < 1e-3) fail("the ankle is at the hip (|(x, y)| < 1 mm)");
}

std::optional<model::Leg> parse_leg(std::string_view v, const std::string& name, int line) {
  for (std::size_t i = 0; i < model::kLegTexts.size(); ++i)
    if (v == model::kLegTexts[i]) return static_cast<model::Leg>(i);
  if (v == "either") return std::nullopt;
  fail_at(name, line, "leg must be left, right or either (got '" + std::string(v) + "')");
}

}  // namespace

ReferenceTrajectory::ReferenceTrajectory(std::vector<ReferenceSample> samples, std::string source,
                                         std::optional<model::Leg> leg, const std::string& name)
    : samples_(std::move(samples)), source_(std::move(source)), leg_(leg) {
  for (std::size_t i = 0; i < samples_.size(); ++i) {
    check_sample(samples_[i], i > 0 ? &samples_[i - 1] : nullptr,
                 name + ": sample " + std::to_string(i));
  }
  if (samples_.size() < static_cast<std::size_t>(kMinSamples)) {
    throw ReferenceError(name + ": needs at least " + std::to_string(kMinSamples) +
                         " samples over the cycle (got " + std::to_string(samples_.size()) + ")");
  }
}

ReferenceTrajectory ReferenceTrajectory::load(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ReferenceError(file.string() + ": cannot open the reference trajectory file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ReferenceError(file.string() + ": read error");
  return parse(text.str(), file.string());
}

ReferenceTrajectory ReferenceTrajectory::parse(std::string_view text, const std::string& name) {
  std::vector<ReferenceSample> samples;
  std::string source;
  std::optional<model::Leg> leg;
  bool header = false;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const auto end = std::min(text.find('\n', pos), text.size());
    const std::string_view line = trim(text.substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    if (line.empty()) continue;
    if (line.front() == '#') {
      const std::string_view body = trim(line.substr(1));
      const auto colon = body.find(':');
      if (!header && colon != std::string_view::npos) {
        const std::string_view key = trim(body.substr(0, colon));
        const std::string_view value = trim(body.substr(colon + 1));
        if (key == "source") source = value;
        if (key == "leg") leg = parse_leg(value, name, line_no);
      }
      continue;
    }
    if (!header) {
      std::string squeezed;
      for (char c : line) {
        if (c != ' ' && c != '\t') squeezed += c;
      }
      if (squeezed != "phase,x,y") {
        fail_at(name, line_no,
                "expected the header row 'phase,x,y' (got '" + std::string(line) + "')");
      }
      header = true;
      continue;
    }
    ReferenceSample s;
    double* fields[3] = {&s.phase, &s.ankle.x(), &s.ankle.y()};
    std::size_t at = 0;
    for (int f = 0; f < 3; ++f) {
      const auto comma = f < 2 ? line.find(',', at) : line.size();
      if (comma == std::string_view::npos) {
        fail_at(name, line_no,
                "expected 3 comma-separated numbers phase,x,y (got '" + std::string(line) + "')");
      }
      const std::string_view field = trim(line.substr(at, comma - at));
      const char* first = field.data();
      const char* last = field.data() + field.size();
      if (!field.empty() && *first == '+') ++first;
      const auto [ptr, ec] = std::from_chars(first, last, *fields[f]);
      if (field.empty() || ec != std::errc() || ptr != last) {
        static constexpr const char* kNames[3] = {"phase", "x", "y"};
        fail_at(name, line_no,
                std::string(kNames[f]) + ": not a number ('" + std::string(field) + "')");
      }
      at = comma + 1;
    }
    check_sample(s, samples.empty() ? nullptr : &samples.back(),
                 name + ":" + std::to_string(line_no));
    samples.push_back(s);
  }
  if (!header) throw ReferenceError(name + ": no header row 'phase,x,y'");
  return ReferenceTrajectory(std::move(samples), std::move(source), leg, name);
}

model::Vec2 ReferenceTrajectory::at(double phase) const {
  const double x = phase - std::floor(phase);
  // First sample with a phase above x; the segment is [i - 1, i] with wrap-around.
  const auto it = std::upper_bound(samples_.begin(), samples_.end(), x,
                                   [](double v, const ReferenceSample& s) { return v < s.phase; });
  const std::size_t n = samples_.size();
  const std::size_t hi = static_cast<std::size_t>(it - samples_.begin()) % n;
  const std::size_t lo = (hi + n - 1) % n;
  double a = samples_[lo].phase, b = samples_[hi].phase;
  double xx = x;
  if (b <= a) b += 1;  // the segment through the cycle's end
  if (xx < a) xx += 1;
  const double t = (xx - a) / (b - a);
  return (1 - t) * samples_[lo].ankle + t * samples_[hi].ankle;
}

model::Vec2 ReferenceTrajectory::centre() const {
  // Mean of a piecewise-linear periodic path: each segment contributes its midpoint times its
  // phase span.
  model::Vec2 sum = model::Vec2::Zero();
  const std::size_t n = samples_.size();
  for (std::size_t i = 0; i < n; ++i) {
    const ReferenceSample& a = samples_[i];
    const ReferenceSample& b = samples_[(i + 1) % n];
    const double span = i + 1 < n ? b.phase - a.phase : b.phase + 1 - a.phase;
    sum += 0.5 * (a.ankle + b.ankle) * span;
  }
  return sum;
}

ReferenceTrajectory ReferenceTrajectory::scaled(const model::Vec2& factors) const {
  for (int k = 0; k < 2; ++k) {
    if (!(factors[k] > 0 && factors[k] <= kMaxScale)) {
      throw ReferenceError(std::string("reference scaling: the ") +
                           (k == 0 ? "horizontal (x)" : "vertical (y)") +
                           " factor must be in (0, " + number_text(kMaxScale) + "] (got " +
                           number_text(factors[k]) + ")");
    }
  }
  const model::Vec2 c = centre();
  std::vector<ReferenceSample> out = samples_;
  for (ReferenceSample& s : out) s.ankle = c + factors.cwiseProduct(s.ankle - c);
  std::string source = source_ + (source_.empty() ? "" : "; ") +
                       "displacement about the centre "
                       "scaled by x " +
                       number_text(factors.x()) + ", y " + number_text(factors.y());
  return ReferenceTrajectory(std::move(out), std::move(source), leg_, "scaled reference");
}

std::vector<model::Vec2> ReferenceTrajectory::resampled(int n) const {
  if (n < 1) throw ReferenceError("reference: resampled() needs n >= 1");
  std::vector<model::Vec2> out(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = at(static_cast<double>(i) / n);
  return out;
}

std::string ReferenceTrajectory::to_text(const std::vector<std::string>& extra_comments) const {
  std::string out = "# exodyad reference ankle trajectory, format 1\n";
  if (!source_.empty()) out += "# source: " + source_ + "\n";
  out += std::string("# leg: ") + (leg_ ? model::to_string(*leg_) : "either") + "\n";
  out +=
      "# frame: ankle relative to the hip joint centre, gravity-aligned, sagittal; "
      "x forward, y up; m\n";
  out += "# sampling: " + std::to_string(samples_.size()) +
         " samples; phase in cycles from this leg's heel strike\n";
  for (const std::string& c : extra_comments) out += "# " + c + "\n";
  out += "phase,x,y\n";
  char row[96];
  for (const ReferenceSample& s : samples_) {
    std::snprintf(row, sizeof row, "%.6f,%.7f,%.7f\n", s.phase, s.ankle.x(), s.ankle.y());
    out += row;
  }
  return out;
}

}  // namespace exodyad::display
