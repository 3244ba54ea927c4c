#pragma once
// What the run tests (host, cli) read back from a session folder: events by kind and a
// trial's CSV by column (events.csv itself: tests/integration/engine_session.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "integration/engine_session.hpp"
#include "log/csv.hpp"
#include "log/event.hpp"

namespace exodyad::script::test {

using engine::testing::read_events;

inline std::vector<const log::Event*> of_kind(const std::vector<log::Event>& events,
                                              log::EventKind kind) {
  std::vector<const log::Event*> out;
  for (const log::Event& e : events)
    if (e.kind == kind) out.push_back(&e);
  return out;
}

// One trial's CSV: the columns by name, the fields as text.
struct TrialCsv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double number(std::size_t row, const std::string& name) const {
    return std::stod(rows[row][column(name)]);
  }
};

inline TrialCsv read_trial(const std::filesystem::path& file) {
  TrialCsv t;
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line)) {
    ADD_FAILURE() << "empty or missing " << file;
    return t;
  }
  log::split_csv_line(line, t.header);
  while (std::getline(in, line)) {
    t.rows.emplace_back();
    log::split_csv_line(line, t.rows.back());
  }
  return t;
}

}  // namespace exodyad::script::test
