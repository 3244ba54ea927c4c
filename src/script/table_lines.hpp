#pragma once
// Where the keys of a returned table are written in its Lua source. A table carries no lines of
// its own, and hardware descriptions repeat leaf names (both exos have a `can_interface`, every
// joint a `sign`), so an error about "A.drives.left_knee.sign" is located by the whole key path:
// a light scan of the source (comments, strings and long brackets skipped) follows the nesting
// of the table constructors and records every `key =` with its chain of enclosing keys.
//
// The constructor after the chunk's (last) `return` is the root. A key whose path is not found
// there (the table was built in a local, `A = common`, or returned by a local function) is looked
// for by the longest tail of its path that names exactly one place in the file; none or several:
// line 0 (the message then names the file and the key path alone). Good enough for descriptions
// written as tables, never a Lua parser.
#include <string>
#include <vector>

namespace exodyad::script {

class TableLines {
 public:
  static TableLines scan(const std::string& source);

  // The line of the key at `path` ("A.drives.left_knee.sign"; positional entries as "[2]"),
  // 0 if it cannot be told.
  int line_of(const std::string& path) const;

  struct Key {
    std::vector<std::string> chain;  // enclosing keys and the key itself
    bool in_return = false;          // inside the constructor after `return`
    int line = 0;
  };
  const std::vector<Key>& keys() const { return keys_; }

 private:
  std::vector<Key> keys_;
};

}  // namespace exodyad::script
