#pragma once
// The slave's PDO engine: communication (0x1400/0x1800) and mapping
// (0x1600/0x1A00) objects in the dictionary, RPDO reception (synchronous
// types buffer until the next SYNC, 0xFE/0xFF apply at once, event-timer
// deadline monitoring) and TPDO transmission (types 1..240 every n-th SYNC,
// 0 on the SYNC after an application event, 0xFE/0xFF on change or event
// timer, with inhibit time). Mappings resolve to entry pointers when sub 0 is
// written, so a PDO costs no lookup and no allocation.
#include <array>
#include <cstdint>

#include "can/frame.hpp"
#include "canopen/object_dictionary.hpp"
#include "canopen/pdo.hpp"
#include "canopen/types.hpp"

namespace exodyad::canopen {

class FrameOutput {
 public:
  virtual ~FrameOutput() = default;
  virtual void send(const can::Frame& frame) = 0;
};

class SlavePdos : public ObjectObserver {
 public:
  static constexpr unsigned kMaxPdos = 8;  // per direction
  enum class Direction : std::uint8_t { Receive, Transmit };

  // Adds the communication and mapping objects for `rpdos` RPDOs and `tpdos`
  // TPDOs (before freeze). PDOs 1..4 default to the predefined COB-IDs with
  // the valid bit cleared only once configured (set_default or SDO).
  static void add_objects(ObjectDictionary& od, NodeId node, unsigned rpdos, unsigned tpdos);

  SlavePdos(ObjectDictionary& od, unsigned rpdos, unsigned tpdos);

  // A default configuration (valid), restored by reset communication.
  // Throws std::invalid_argument naming the PDO when an object is missing,
  // not mappable or of another size.
  void set_default(Direction dir, unsigned number, const PdoConfig& config);
  // Re-read every PDO from the dictionary (after an NMT reset).
  void rebuild();

  // An RPDO of this node: true if `f` matched one (applied or buffered).
  // Returns false for any other frame. `length_error` is set when the
  // frame was shorter than the mapping (CiA 301: EMCY 0x8210).
  bool on_rpdo(const can::Frame& f, Time now, bool& length_error);
  // SYNC: apply buffered synchronous RPDOs.
  void apply_sync_rpdos();
  // SYNC: sample and send the synchronous TPDOs due at this SYNC.
  void send_sync_tpdos(Time now, FrameOutput& out);
  // Event-driven TPDOs (change, event timer, inhibit) and RPDO deadlines.
  // Returns the number of RPDOs whose event timer expired since the last call.
  unsigned poll(Time now, FrameOutput& out);
  // An application event for TPDO n (1-based): type 0 sends at the next SYNC,
  // 0xFE/0xFF as soon as the inhibit time allows.
  void trigger(unsigned tpdo);

  bool tpdo_valid(unsigned tpdo) const { return tx_.at(tpdo - 1).valid; }

  // CiA 301 lets a device refuse PDO configuration in NMT Operational (re-mapping there is
  // optional): with `allowed` false every write to a PDO's parameters is aborted with 0x08000022
  // (present device state) while the node is operational. Default: allowed.
  void allow_changes_in_operational(bool allowed) { changes_in_operational_ = allowed; }
  void set_operational(bool operational) { operational_ = operational; }

  SdoAbort before_write(const ObjectEntry& entry, std::uint32_t raw) override;
  void after_write(const ObjectEntry& entry) override;

 private:
  struct Pdo {
    std::uint16_t comm = 0;  // 0x1400+n or 0x1800+n
    bool valid = false;
    std::uint32_t cob_id = 0;
    std::uint8_t type = 0;
    Duration inhibit{}, event{};
    PdoMapping mapping;
    std::array<ObjectEntry*, PdoMapping::kMaxEntries> entries{};
    // receive
    PdoValues pending{};
    bool has_pending = false;
    Time last_rx{};
    bool deadline_armed = false, deadline_missed = false;
    // transmit
    unsigned sync_count = 0;
    bool triggered = false;
    bool sent_once = false;
    Time last_tx{};
    PdoValues last_values{};
  };
  void load(Pdo& p, Direction dir);
  void load_mapping(Pdo& p, std::uint16_t map_index);
  void send(Pdo& p, Time now, FrameOutput& out);
  void sample(const Pdo& p, PdoValues& v) const;
  Pdo* pdo_for(std::uint16_t index, Direction& dir);
  SdoAbort check_mapping(std::uint16_t map_index, std::uint8_t count) const;

  ObjectDictionary& od_;
  unsigned rpdos_, tpdos_;
  std::array<Pdo, kMaxPdos> rx_{}, tx_{};
  bool changes_in_operational_ = true, operational_ = false;
};

}  // namespace exodyad::canopen
