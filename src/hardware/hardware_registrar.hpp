#pragma once
// Internal to the hardware layer: how the hardware description's keys are registered. One call per
// key builds the Schema entry (reader, unit, range, documented default taken from the engine's
// defaults) and a probe that reads the key's value back out of a HardwareDescription (in the
// file's unit), so that descriptions can be compared key by key (hardware_values()) and the
// documented defaults never drift from the code's.
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "hardware/hardware.hpp"
#include "script/schema.hpp"

namespace exodyad::script::hwkeys {

using HW = HardwareDescription;

struct Probe {
  std::string path;
  std::function<std::string(const HW&)> value;
};

// A number's unit in the file, its factor to SI and its range (in the file's unit).
struct Num {
  const char* unit = "";
  double to_si = 1;
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;
  bool integer = false;
  bool required = false;
};

// The unit and range of a number's spec (type, default and doc are the caller's).
inline NumberSpec range_of(const Num& n) {
  NumberSpec spec;
  spec.unit = n.unit;
  spec.min = n.min;
  spec.max = n.max;
  spec.min_exclusive = n.min_exclusive;
  spec.max_exclusive = n.max_exclusive;
  return spec;
}

inline std::string exact(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
inline std::string shown(double v, const std::string& unit) {
  return detail::format_number(v) + (unit.empty() ? "" : " " + unit);
}

// overrides = { ["A.heartbeat.drive_consumer_ms"] = "why", ... } into `out`, sorted by key
// (hardware.cpp).
void read_overrides(const ReadContext& c, int idx, const std::string& path,
                    std::vector<engine::SafetyOverride>& out);

template <class U>
class Reg {
 public:
  using Lens = std::function<const U*(const HW&)>;

  Reg(std::string what, std::string prefix, Lens lens, const HW& defaults,
      std::vector<Probe>& probes)
      : schema(std::move(what)),
        prefix_(std::move(prefix)),
        lens_(std::move(lens)),
        defaults_(defaults),
        probes_(probes) {}

  Schema<U> schema;

  // access: U& -> an arithmetic field.
  template <class A>
  Reg& number(const std::string& key, const Num& n, std::string doc, A access) {
    NumberSpec spec = range_of(n);
    spec.integer = n.integer;
    spec.required = n.required;
    const double to_si = n.to_si;
    const std::string unit = n.unit;
    spec.default_doc =
        default_text([&](const U& u) { return shown(get(access, u) / to_si, unit); });
    schema.number(key, spec, std::move(doc), [access, to_si](U& u, double v) {
      auto& field = access(u);
      field = static_cast<std::remove_reference_t<decltype(field)>>(v * to_si);
    });
    probe(key, [access, to_si](const U& u) { return exact(get(access, u) / to_si); });
    return *this;
  }

  // A value behind accessors in SI: get(const U&) -> double, set(U&, double).
  template <class G, class S>
  Reg& number_via(const std::string& key, const Num& n, std::string doc, G get_si, S set_si) {
    NumberSpec spec = range_of(n);
    const double to_si = n.to_si;
    const std::string unit = n.unit;
    spec.default_doc = default_text([&](const U& u) { return shown(get_si(u) / to_si, unit); });
    schema.number(key, spec, std::move(doc),
                  [set_si, to_si](U& u, double v) { set_si(u, v * to_si); });
    probe(key, [get_si, to_si](const U& u) { return exact(get_si(u) / to_si); });
    return *this;
  }

  // access: U& -> std::optional<double>& (absent = the URDF's value).
  template <class A>
  Reg& optional_number(const std::string& key, const Num& n, std::string default_doc,
                       std::string doc, A access) {
    NumberSpec spec = range_of(n);
    spec.default_doc = std::move(default_doc);
    const double to_si = n.to_si;
    schema.number(key, spec, std::move(doc),
                  [access, to_si](U& u, double v) { access(u) = v * to_si; });
    probe(key, [access, to_si](const U& u) {
      const auto& o = access(const_cast<U&>(u));
      return o ? exact(*o / to_si) : std::string("absent");
    });
    return *this;
  }

  template <class A>
  Reg& boolean(const std::string& key, std::string doc, A access) {
    schema.custom(key, "boolean",
                  default_text([&](const U& u) { return get_bool(access, u) ? "true" : "false"; }),
                  std::move(doc),
                  [access](U& u, const ReadContext& c, int idx, const std::string& path) {
                    access(u) = detail::read_boolean(c, idx, path);
                  });
    probe(key,
          [access](const U& u) { return std::string(get_bool(access, u) ? "true" : "false"); });
    return *this;
  }

  // set: (U&, const std::string&); get: (const U&) -> std::string.
  template <class S, class G>
  Reg& string(const std::string& key, std::string default_doc, std::string doc, S set, G get) {
    schema.custom(key, "string", std::move(default_doc), std::move(doc),
                  [set](U& u, const ReadContext& c, int idx, const std::string& path) {
                    set(u, detail::read_string(c, idx, path));
                  });
    probe(key, get);
    return *this;
  }

  // A word of `words` for an enum-like field; access: U& -> the field.
  template <class E, class A>
  Reg& choice(const std::string& key, std::vector<std::pair<std::string, E>> words, std::string doc,
              A access) {
    std::vector<std::string> names;
    for (const auto& w : words) names.push_back(w.first);
    const auto word_of = [words](E v) {
      for (const auto& w : words)
        if (w.second == v) return w.first;
      return std::string("?");
    };
    schema.custom(
        key, detail::choice_doc(names),
        default_text([&](const U& u) { return "\"" + word_of(access(const_cast<U&>(u))) + "\""; }),
        std::move(doc),
        [words, names, access](U& u, const ReadContext& c, int idx, const std::string& path) {
          const std::string w = detail::read_choice(c, idx, path, names);
          for (const auto& p : words)
            if (p.first == w) access(u) = p.second;
        });
    probe(key, [word_of, access](const U& u) { return word_of(access(const_cast<U&>(u))); });
    return *this;
  }

  // A nested table read into access(u) (U& -> V&) with the keys `build` registers on a
  // Reg<V>. peek: the value behind an optional table (nullptr: absent), default &access(u).
  // document = false: listed as one key (its doc says which keys it takes).
  template <class V, class A, class B>
  Reg& table(const std::string& key, std::string doc, A access, B build, bool document = true,
             std::function<const V*(const U&)> peek = {}) {
    if (!peek) peek = [access](const U& u) -> const V* { return &access(const_cast<U&>(u)); };
    const Lens parent = lens_;
    typename Reg<V>::Lens lens = [parent, peek](const HW& h) -> const V* {
      const U* u = parent(h);
      return u ? peek(*u) : nullptr;
    };
    Reg<V> sub(schema.what() + "." + key, detail::join(prefix_, key), lens, defaults_, probes_);
    build(sub);
    schema.template table<V>(key, std::move(sub.schema), std::move(doc),
                             std::function<V&(U&)>(access), false, document);
    return *this;
  }

  // Per-coordinate numbers: `names[i]` is entry i of access(u) (a Vec4, Vec5 or std::array).
  template <class A>
  Reg& per(const std::string& key, const std::vector<std::string>& names, const Num& n,
           std::string doc, A access) {
    return table<U>(
        key, std::move(doc), [](U& u) -> U& { return u; },
        [&](Reg<U>& r) {
          for (std::size_t i = 0; i < names.size(); ++i)
            r.number(
                names[i], n, "", [ access, i ](U & u) -> auto& { return access(u)[i]; });
        });
  }

  void probe(const std::string& key, std::function<std::string(const U&)> f) {
    const Lens lens = lens_;
    probes_.push_back({detail::join(prefix_, key), [lens, f](const HW& h) {
                         const U* u = lens(h);
                         return u ? f(*u) : std::string("absent");
                       }});
  }

 private:
  template <class A>
  static double get(const A& access, const U& u) {
    return static_cast<double>(access(const_cast<U&>(u)));
  }
  template <class A>
  static bool get_bool(const A& access, const U& u) {
    return static_cast<bool>(access(const_cast<U&>(u)));
  }
  template <class F>
  std::string default_text(F f) const {
    const U* d = lens_(defaults_);
    return d ? f(*d) : std::string("none");
  }

  std::string prefix_;
  Lens lens_;
  const HW& defaults_;
  std::vector<Probe>& probes_;
};

struct Registry {
  Schema<HW> schema{"hardware description"};
  std::vector<Probe> probes;
};

// The keys (hardware_schema.cpp).
const Registry& registry();

}  // namespace exodyad::script::hwkeys
