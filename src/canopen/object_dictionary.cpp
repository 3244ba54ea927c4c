#include "canopen/object_dictionary.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "canopen/types.hpp"

namespace exodyad::canopen {

namespace {

std::string where(std::uint16_t index, std::uint8_t sub) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "object 0x%04X:%02X", index, sub);
  return buf;
}

bool before(const ObjectEntry& e, std::uint32_t key) {
  return ((static_cast<std::uint32_t>(e.index) << 8) | e.sub) < key;
}

std::uint32_t key(std::uint16_t index, std::uint8_t sub) {
  return (static_cast<std::uint32_t>(index) << 8) | sub;
}

// The raw pattern of a numeric type read as a double (for range checks).
double raw_as_double(DataType t, std::uint32_t raw) {
  switch (t) {
    case DataType::U8:
      return from_raw<std::uint8_t>(raw);
    case DataType::U16:
      return from_raw<std::uint16_t>(raw);
    case DataType::U32:
      return from_raw<std::uint32_t>(raw);
    case DataType::I8:
      return from_raw<std::int8_t>(raw);
    case DataType::I16:
      return from_raw<std::int16_t>(raw);
    case DataType::I32:
      return from_raw<std::int32_t>(raw);
    case DataType::F32:
      return from_raw<float>(raw);
    case DataType::VisibleString:
      break;
  }
  return 0;
}

std::uint32_t width_mask(DataType t) {
  const std::size_t n = type_size(t);
  return n >= 4 ? 0xFFFFFFFFu : (1u << (8 * n)) - 1;
}

}  // namespace

const char* to_string(DataType t) {
  switch (t) {
    case DataType::U8:
      return "u8";
    case DataType::U16:
      return "u16";
    case DataType::U32:
      return "u32";
    case DataType::I8:
      return "i8";
    case DataType::I16:
      return "i16";
    case DataType::I32:
      return "i32";
    case DataType::F32:
      return "f32";
    case DataType::VisibleString:
      return "visible_string";
  }
  return "?";
}

std::size_t type_size(DataType t) {
  switch (t) {
    case DataType::U8:
    case DataType::I8:
      return 1;
    case DataType::U16:
    case DataType::I16:
      return 2;
    case DataType::U32:
    case DataType::I32:
    case DataType::F32:
      return 4;
    case DataType::VisibleString:
      return 0;
  }
  return 0;
}

const char* to_string(Access a) {
  switch (a) {
    case Access::RO:
      return "ro";
    case Access::WO:
      return "wo";
    case Access::RW:
      return "rw";
    case Access::Const:
      return "const";
  }
  return "?";
}

void ObjectEntry::check_type(DataType t) const {
  if (t != type)
    throw std::invalid_argument(where(index, sub) + " (" + name + ") is " + to_string(type) +
                                ", accessed as " + to_string(t));
}

ObjectEntry& ObjectDictionary::add_raw(std::uint16_t index, std::uint8_t sub, DataType type,
                                       Access access, std::uint32_t default_raw, std::string name,
                                       bool pdo_mappable) {
  if (frozen_)
    throw std::logic_error("ObjectDictionary: add " + where(index, sub) + " after freeze");
  const std::uint32_t k = key(index, sub);
  auto it = std::lower_bound(entries_.begin(), entries_.end(), k, before);
  if (it != entries_.end() && it->index == index && it->sub == sub)
    throw std::invalid_argument("ObjectDictionary: duplicate " + where(index, sub) + " (" + name +
                                ")");
  ObjectEntry e;
  e.index = index;
  e.sub = sub;
  e.type = type;
  e.access = access;
  e.pdo_mappable = pdo_mappable && type != DataType::VisibleString;
  if (type != DataType::VisibleString) default_raw &= width_mask(type);
  e.raw = e.default_raw = default_raw;
  e.name = std::move(name);
  return *entries_.insert(it, std::move(e));
}

ObjectEntry& ObjectDictionary::add_string(std::uint16_t index, std::uint8_t sub, Access access,
                                          std::string default_value, std::string name) {
  if (default_value.size() > kMaxStringLength)
    throw std::invalid_argument("ObjectDictionary: " + where(index, sub) + " default string of " +
                                std::to_string(default_value.size()) + " bytes exceeds " +
                                std::to_string(kMaxStringLength));
  ObjectEntry& e = add_raw(index, sub, DataType::VisibleString, access, 0, std::move(name));
  e.text = e.default_text = std::move(default_value);
  return e;
}

void ObjectDictionary::set_range(std::uint16_t index, std::uint8_t sub, double min, double max) {
  ObjectEntry& e = at(index, sub);
  if (e.type == DataType::VisibleString)
    throw std::invalid_argument("ObjectDictionary: " + where(index, sub) +
                                " is a string: no range");
  if (!(min <= max))
    throw std::invalid_argument("ObjectDictionary: " + where(index, sub) + " range min > max");
  e.has_range = true;
  e.min = min;
  e.max = max;
}

void ObjectDictionary::set_observer(std::uint16_t index, std::uint8_t sub,
                                    ObjectObserver* observer) {
  at(index, sub).observer = observer;
}

ObjectEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t sub) {
  const std::uint32_t k = key(index, sub);
  auto it = std::lower_bound(entries_.begin(), entries_.end(), k, before);
  return (it != entries_.end() && it->index == index && it->sub == sub) ? &*it : nullptr;
}

const ObjectEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t sub) const {
  return const_cast<ObjectDictionary*>(this)->find(index, sub);
}

bool ObjectDictionary::has_index(std::uint16_t index) const {
  auto it = std::lower_bound(entries_.begin(), entries_.end(), key(index, 0), before);
  return it != entries_.end() && it->index == index;
}

ObjectEntry& ObjectDictionary::at(std::uint16_t index, std::uint8_t sub) {
  ObjectEntry* e = find(index, sub);
  if (!e) throw std::invalid_argument("ObjectDictionary: no " + where(index, sub));
  return *e;
}

const ObjectEntry& ObjectDictionary::at(std::uint16_t index, std::uint8_t sub) const {
  return const_cast<ObjectDictionary*>(this)->at(index, sub);
}

SdoAbort ObjectDictionary::read(std::uint16_t index, std::uint8_t sub, std::span<std::uint8_t> out,
                                std::size_t& size) const {
  size = 0;
  const ObjectEntry* e = find(index, sub);
  if (!e) return has_index(index) ? SdoAbort::NoSubIndex : SdoAbort::NoObject;
  if (!e->readable()) return SdoAbort::ReadWriteOnly;
  const std::size_t n = e->size();
  if (n > out.size()) return SdoAbort::OutOfMemory;
  if (e->type == DataType::VisibleString) {
    std::memcpy(out.data(), e->text.data(), n);
  } else {
    for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>(e->raw >> (8 * i));
  }
  size = n;
  return SdoAbort::None;
}

SdoAbort ObjectDictionary::write(std::uint16_t index, std::uint8_t sub,
                                 std::span<const std::uint8_t> data, bool size_known) {
  ObjectEntry* e = find(index, sub);
  if (!e) return has_index(index) ? SdoAbort::NoSubIndex : SdoAbort::NoObject;
  if (!e->writable()) return SdoAbort::WriteReadOnly;
  if (e->type == DataType::VisibleString) {
    if (data.size() > kMaxStringLength) return SdoAbort::TypeLengthHigh;
    if (e->observer) {
      if (SdoAbort a = e->observer->before_write(*e, 0); a != SdoAbort::None) return a;
    }
    e->text.assign(reinterpret_cast<const char*>(data.data()), data.size());
  } else {
    const std::size_t n = type_size(e->type);
    if (size_known && data.size() > n) return SdoAbort::TypeLengthHigh;
    if (data.size() < n) return SdoAbort::TypeLengthLow;
    std::uint32_t raw = 0;
    for (std::size_t i = 0; i < n; ++i) raw |= static_cast<std::uint32_t>(data[i]) << (8 * i);
    if (e->has_range) {
      const double v = raw_as_double(e->type, raw);
      if (v > e->max) return SdoAbort::ValueHigh;
      if (v < e->min) return SdoAbort::ValueLow;
    }
    if (e->observer) {
      if (SdoAbort a = e->observer->before_write(*e, raw); a != SdoAbort::None) return a;
    }
    e->raw = raw;
  }
  if (e->observer) e->observer->after_write(*e);
  return SdoAbort::None;
}

void ObjectDictionary::write_from_pdo(ObjectEntry& entry, std::uint32_t raw) {
  raw &= width_mask(entry.type);
  if (entry.observer && entry.observer->before_write(entry, raw) != SdoAbort::None) return;
  entry.raw = raw;
  if (entry.observer) entry.observer->after_write(entry);
}

void ObjectDictionary::reset(std::uint16_t lo, std::uint16_t hi) {
  for (ObjectEntry& e : entries_) {
    if (e.index < lo || e.index > hi) continue;
    e.raw = e.default_raw;
    if (e.type == DataType::VisibleString) e.text = e.default_text;
  }
}

}  // namespace exodyad::canopen
