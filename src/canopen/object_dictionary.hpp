#pragma once
// The slave side's object dictionary: typed entries addressed by (index, sub)
// with CiA 301 access rights, defaults for the NMT resets, optional value
// ranges and an observer per entry (how the SDO server, the PDO engine and the
// CiA 402 device react to writes without std::function on the tick path).
//
// Built once, then frozen (SlaveNode freezes it): after freeze() entries never
// move, so the PDO engine resolves its mapping to entry pointers and a PDO
// costs no lookup and no allocation.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "canopen/sdo_abort.hpp"

namespace exodyad::canopen {

enum class DataType : std::uint8_t { U8, U16, U32, I8, I16, I32, F32, VisibleString };
const char* to_string(DataType t);
// Bytes of a numeric type; 0 for a visible string (variable length).
std::size_t type_size(DataType t);

// ro: read only (the device may change it); const: never changes; wo: write only.
enum class Access : std::uint8_t { RO, WO, RW, Const };
const char* to_string(Access a);

inline constexpr std::size_t kMaxStringLength = 255;

template <class T>
constexpr DataType data_type_of() {
  if constexpr (std::is_same_v<T, std::uint8_t>)
    return DataType::U8;
  else if constexpr (std::is_same_v<T, std::uint16_t>)
    return DataType::U16;
  else if constexpr (std::is_same_v<T, std::uint32_t>)
    return DataType::U32;
  else if constexpr (std::is_same_v<T, std::int8_t>)
    return DataType::I8;
  else if constexpr (std::is_same_v<T, std::int16_t>)
    return DataType::I16;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return DataType::I32;
  else if constexpr (std::is_same_v<T, float>)
    return DataType::F32;
  else
    static_assert(sizeof(T) == 0, "not a CANopen numeric type");
}

// A value of T as its little-endian bit pattern in the low bytes of a u32
// (the PDO and SDO wire format), and back.
template <class T>
constexpr std::uint32_t to_raw(T v) {
  if constexpr (std::is_same_v<T, float>)
    return std::bit_cast<std::uint32_t>(v);
  else
    return static_cast<std::uint32_t>(static_cast<std::make_unsigned_t<T>>(v));
}
template <class T>
constexpr T from_raw(std::uint32_t raw) {
  if constexpr (std::is_same_v<T, float>)
    return std::bit_cast<float>(raw);
  else
    return static_cast<T>(static_cast<std::make_unsigned_t<T>>(raw));
}

struct ObjectEntry;

// Reacts to writes from the bus (SDO download or RPDO); local writes through
// set() are the application's own and do not notify.
class ObjectObserver {
 public:
  virtual ~ObjectObserver() = default;
  // Before a numeric value is stored; a non-None abort refuses the write.
  virtual SdoAbort before_write(const ObjectEntry& /*entry*/, std::uint32_t /*raw*/) {
    return SdoAbort::None;
  }
  virtual void after_write(const ObjectEntry& /*entry*/) {}
};

struct ObjectEntry {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  DataType type = DataType::U8;
  Access access = Access::RO;
  bool pdo_mappable = false;
  std::uint32_t raw = 0;  // numeric value (see to_raw)
  std::uint32_t default_raw = 0;
  bool has_range = false;
  double min = 0, max = 0;
  std::string text, default_text;  // visible strings
  std::string name;
  ObjectObserver* observer = nullptr;

  bool readable() const { return access != Access::WO; }
  bool writable() const { return access == Access::WO || access == Access::RW; }
  std::size_t size() const {
    return type == DataType::VisibleString ? text.size() : type_size(type);
  }

  template <class T>
  T get() const {
    check_type(data_type_of<T>());
    return from_raw<T>(raw);
  }
  template <class T>
  void set(T v) {
    check_type(data_type_of<T>());
    raw = to_raw(v);
  }
  void check_type(DataType t) const;
};

class ObjectDictionary {
 public:
  ObjectDictionary() = default;
  ObjectDictionary(const ObjectDictionary&) = delete;
  ObjectDictionary& operator=(const ObjectDictionary&) = delete;

  // Adds one numeric entry. Throws std::invalid_argument on a duplicate
  // (index, sub) and std::logic_error after freeze().
  template <class T>
  ObjectEntry& add(std::uint16_t index, std::uint8_t sub, Access access, T default_value,
                   std::string name, bool pdo_mappable = false) {
    return add_raw(index, sub, data_type_of<T>(), access, to_raw(default_value), std::move(name),
                   pdo_mappable);
  }
  ObjectEntry& add_raw(std::uint16_t index, std::uint8_t sub, DataType type, Access access,
                       std::uint32_t default_raw, std::string name, bool pdo_mappable = false);
  ObjectEntry& add_string(std::uint16_t index, std::uint8_t sub, Access access,
                          std::string default_value, std::string name);
  // Limits for downloads (inclusive, in the entry's type); throws if min > max.
  void set_range(std::uint16_t index, std::uint8_t sub, double min, double max);
  void set_observer(std::uint16_t index, std::uint8_t sub, ObjectObserver* observer);

  void freeze() { frozen_ = true; }
  bool frozen() const { return frozen_; }

  ObjectEntry* find(std::uint16_t index, std::uint8_t sub);
  const ObjectEntry* find(std::uint16_t index, std::uint8_t sub) const;
  bool has_index(std::uint16_t index) const;
  // find() that throws std::invalid_argument naming the missing object.
  ObjectEntry& at(std::uint16_t index, std::uint8_t sub);
  const ObjectEntry& at(std::uint16_t index, std::uint8_t sub) const;

  template <class T>
  T get(std::uint16_t index, std::uint8_t sub) const {
    return at(index, sub).get<T>();
  }
  // The application's own write: no access check, no observer.
  template <class T>
  void set(std::uint16_t index, std::uint8_t sub, T value) {
    at(index, sub).set(value);
  }

  // SDO upload: the value's bytes (little-endian) into out; size in `size`.
  // Aborts: NoObject, NoSubIndex, ReadWriteOnly, OutOfMemory (out too small).
  SdoAbort read(std::uint16_t index, std::uint8_t sub, std::span<std::uint8_t> out,
                std::size_t& size) const;
  // SDO download of `data` with access, length and range checks and the
  // observer. size_known = false (expedited without size): a numeric entry
  // takes the first type_size bytes.
  SdoAbort write(std::uint16_t index, std::uint8_t sub, std::span<const std::uint8_t> data,
                 bool size_known = true);
  // A numeric write from the bus (RPDO): observer, no range or access check.
  void write_from_pdo(ObjectEntry& entry, std::uint32_t raw);

  // Restore defaults of every entry with lo <= index <= hi (NMT resets).
  void reset(std::uint16_t lo, std::uint16_t hi);

  std::span<const ObjectEntry> entries() const { return entries_; }

 private:
  std::vector<ObjectEntry> entries_;  // sorted by (index, sub)
  bool frozen_ = false;
};

}  // namespace exodyad::canopen
