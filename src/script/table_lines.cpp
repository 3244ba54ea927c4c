#include "script/table_lines.hpp"

#include <cctype>
#include <cstddef>

namespace exodyad::script {
namespace {

enum class Tok { Name, String, Number, Punct };

struct Token {
  Tok kind;
  std::string text;  // a name, a string's contents, a punctuation mark
  int line;
};

// Level of a long bracket opening at s[i] ("[[" = 0, "[==[" = 2), -1 if none.
int long_bracket(const std::string& s, std::size_t i) {
  if (i >= s.size() || s[i] != '[') return -1;
  std::size_t j = i + 1;
  while (j < s.size() && s[j] == '=') ++j;
  return j < s.size() && s[j] == '[' ? static_cast<int>(j - i - 1) : -1;
}

// Skips a long bracket of `level` opening at s[i]; returns the index after it.
std::size_t skip_long(const std::string& s, std::size_t i, int level, int& line,
                      std::string* contents) {
  std::string close(static_cast<std::size_t>(level) + 2, '=');
  close.front() = ']';
  close.back() = ']';
  const std::size_t start = i + static_cast<std::size_t>(level) + 2;
  std::size_t end = s.find(close, start);
  if (end == std::string::npos) end = s.size();
  for (std::size_t k = i; k < end; ++k) line += s[k] == '\n';
  if (contents) *contents = s.substr(start, end - start);
  return end == s.size() ? end : end + close.size();
}

std::vector<Token> tokenize(const std::string& s) {
  std::vector<Token> out;
  int line = 1;
  std::size_t i = 0;
  while (i < s.size()) {
    const char c = s[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (c == '-' && i + 1 < s.size() && s[i + 1] == '-') {
      const int level = long_bracket(s, i + 2);
      if (level >= 0) {
        i = skip_long(s, i + 2, level, line, nullptr);
      } else {
        while (i < s.size() && s[i] != '\n') ++i;
      }
    } else if (c == '"' || c == '\'') {
      const int at = line;
      std::string text;
      ++i;
      while (i < s.size() && s[i] != c) {
        if (s[i] == '\\' && i + 1 < s.size()) {
          line += s[i + 1] == '\n';
          text += s[i + 1];
          i += 2;
          continue;
        }
        if (s[i] == '\n') break;  // unfinished string: Lua reported it already
        text += s[i++];
      }
      ++i;
      out.push_back({Tok::String, text, at});
    } else if (c == '[' && long_bracket(s, i) >= 0) {
      const int at = line;
      std::string text;
      i = skip_long(s, i, long_bracket(s, i), line, &text);
      out.push_back({Tok::String, text, at});
    } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i;
      while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '_')) ++j;
      out.push_back({Tok::Name, s.substr(i, j - i), line});
      i = j;
    } else if (std::isdigit(static_cast<unsigned char>(c)) ||
               (c == '.' && i + 1 < s.size() &&
                std::isdigit(static_cast<unsigned char>(s[i + 1])))) {
      std::size_t j = i;
      while (j < s.size()) {
        const char d = s[j];
        const bool exponent_sign =
            (d == '+' || d == '-') && j > i &&
            (s[j - 1] == 'e' || s[j - 1] == 'E' || s[j - 1] == 'p' || s[j - 1] == 'P');
        if (!(std::isalnum(static_cast<unsigned char>(d)) || d == '.' || exponent_sign)) break;
        ++j;
      }
      out.push_back({Tok::Number, s.substr(i, j - i), line});
      i = j;
    } else {
      // Two-character operators that contain '=' must not read as a field's '='.
      static const char* kTwo[] = {"==", "~=", "<=", ">=", "..", "::", "//", "<<", ">>"};
      std::string p(1, c);
      for (const char* two : kTwo)
        if (s.compare(i, 2, two) == 0) p.assign(two, 2);
      out.push_back({Tok::Punct, p, line});
      i += p.size();
    }
  }
  return out;
}

// "[n]": a positional entry's key (built without operator+ on literals: GCC 12's -Wrestrict
// false positive).
std::string positional_key(int n) {
  std::string k(1, '[');
  k += std::to_string(n);
  k.push_back(']');
  return k;
}

bool is(const Token& t, const char* punct) { return t.kind == Tok::Punct && t.text == punct; }

struct Frame {
  std::vector<std::string> chain;
  bool in_return = false;
  int root = 0;  // which top-level constructor the frame is part of
  int positional = 0;
  int nest = 0;             // open ( and [ inside the frame's current field
  bool field_start = true;  // the next token begins a field
  std::string field;        // key of the current field ("[3]" for a positional one)
};

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : path) {
    if (c == '.') {
      parts.push_back(cur);
      cur.clear();
    } else if (c == '[') {
      if (!cur.empty()) parts.push_back(cur);
      cur.assign(1, '[');
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) parts.push_back(cur);
  return parts;
}

}  // namespace

TableLines TableLines::scan(const std::string& source) {
  TableLines out;
  const std::vector<Token> t = tokenize(source);
  std::vector<Frame> frames;
  std::vector<int> key_root;  // per key, its top-level constructor
  int roots = 0, last_return_root = -1;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const Token& tok = t[i];
    if (is(tok, "{")) {
      Frame f;
      if (!frames.empty()) {
        Frame& parent = frames.back();
        if (parent.field_start) parent.field = positional_key(++parent.positional);
        parent.field_start = false;
        f.chain = parent.chain;
        f.chain.push_back(parent.field);
        f.in_return = parent.in_return;
        f.root = parent.root;
      } else {
        f.in_return = i > 0 && t[i - 1].kind == Tok::Name && t[i - 1].text == "return";
        f.root = roots++;
        if (f.in_return) last_return_root = f.root;
      }
      frames.push_back(std::move(f));
      continue;
    }
    if (frames.empty()) continue;
    Frame& f = frames.back();
    if (is(tok, "}")) {
      frames.pop_back();
      continue;
    }
    if (f.nest == 0 && (is(tok, ",") || is(tok, ";"))) {
      f.field_start = true;
      continue;
    }
    if (f.field_start) {
      f.field_start = false;
      if (tok.kind == Tok::Name && i + 1 < t.size() && is(t[i + 1], "=")) {
        f.field = tok.text;
        out.keys_.push_back({f.chain, f.in_return, tok.line});
        out.keys_.back().chain.push_back(tok.text);
        key_root.push_back(f.root);
        ++i;  // the '='
        continue;
      }
      if (is(tok, "[") && i + 3 < t.size() && t[i + 1].kind == Tok::String && is(t[i + 2], "]") &&
          is(t[i + 3], "=")) {
        f.field = t[i + 1].text;
        out.keys_.push_back({f.chain, f.in_return, tok.line});
        out.keys_.back().chain.push_back(f.field);
        key_root.push_back(f.root);
        i += 3;
        continue;
      }
      f.field = positional_key(++f.positional);
    }
    if (is(tok, "(") || is(tok, "[")) ++f.nest;
    if ((is(tok, ")") || is(tok, "]")) && f.nest > 0) --f.nest;
  }
  // The chunk's `return` is its last statement: a `return {` inside a function written before it
  // (`local function x2(can) return {...} end`) builds a table like a local does.
  for (std::size_t k = 0; k < out.keys_.size(); ++k)
    out.keys_[k].in_return = key_root[k] == last_return_root;
  return out;
}

int TableLines::line_of(const std::string& path) const {
  const std::vector<std::string> want = split_path(path);
  if (want.empty()) return 0;
  const auto starts_with = [](const std::vector<std::string>& chain,
                              const std::vector<std::string>& prefix, std::size_t n) {
    if (chain.size() < n) return false;
    for (std::size_t j = 0; j < n; ++j)
      if (chain[j] != prefix[j]) return false;
    return true;
  };
  // The longest head of the path written in the returned constructor.
  std::size_t head = 0;
  int head_line = 0;
  bool any_return = false;
  for (const Key& k : keys_) {
    if (!k.in_return) continue;
    any_return = true;
    const std::size_t n = k.chain.size();
    if (n > head && n <= want.size() && starts_with(want, k.chain, n)) {
      head = n;
      head_line = k.line;
    }
  }
  if (head == want.size()) return head_line;
  if (any_return) {
    // The head's value was written as a constructor: the rest of the path is simply absent.
    for (const Key& k : keys_)
      if (k.in_return && k.chain.size() > head && starts_with(k.chain, want, head)) return 0;
  }
  // The head's value is an expression (a local table, an include): the longest tail of the path
  // after the head that names one place elsewhere in the file.
  for (std::size_t n = want.size() - head; n >= 1; --n) {
    int found = 0, count = 0;
    for (const Key& k : keys_) {
      if (k.in_return || k.chain.size() < n) continue;
      bool match = true;
      for (std::size_t j = 0; j < n && match; ++j)
        match = k.chain[k.chain.size() - n + j] == want[want.size() - n + j];
      if (match) {
        found = k.line;
        ++count;
      }
    }
    if (count == 1) return found;
    if (count > 1) return 0;
  }
  return 0;
}

}  // namespace exodyad::script
