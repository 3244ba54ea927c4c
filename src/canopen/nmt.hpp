#pragma once
// NMT (CiA 301 7.2.8.3): node control commands from the master (COB 0x000,
// [command, node], node 0 = all) and the slave's NMT state machine.
#include <cstdint>

#include "can/bus.hpp"
#include "canopen/types.hpp"

namespace exodyad::canopen {

enum class NmtCommand : std::uint8_t {
  Start = 0x01,
  Stop = 0x02,
  EnterPreOperational = 0x80,
  ResetNode = 0x81,
  ResetCommunication = 0x82,
};
const char* to_string(NmtCommand c);

// Values as they appear in the heartbeat (CiA 301 table 58).
enum class NmtState : std::uint8_t {
  BootUp = 0x00,
  Stopped = 0x04,
  Operational = 0x05,
  PreOperational = 0x7F,
};
const char* to_string(NmtState s);
bool valid_nmt_state(std::uint8_t v);

can::Frame nmt_frame(NmtCommand command, NodeId node);  // node 0 = all nodes
// True for a well-formed NMT frame (COB 0x000, dlc 2, known command).
bool decode_nmt(const can::Frame& f, NmtCommand& command, NodeId& node);

// Master side: node control.
class NmtMaster {
 public:
  explicit NmtMaster(can::Bus& bus) : bus_(bus) {}
  can::SendStatus send(NmtCommand command, NodeId node);  // node 0 = all
  can::SendStatus start(NodeId node) { return send(NmtCommand::Start, node); }
  can::SendStatus stop(NodeId node) { return send(NmtCommand::Stop, node); }
  can::SendStatus enter_preoperational(NodeId node) {
    return send(NmtCommand::EnterPreOperational, node);
  }
  can::SendStatus reset_node(NodeId node) { return send(NmtCommand::ResetNode, node); }
  can::SendStatus reset_communication(NodeId node) {
    return send(NmtCommand::ResetCommunication, node);
  }

 private:
  can::Bus& bus_;
};

// Slave side: which services run in which state (CiA 301 table 59).
class NmtSlave {
 public:
  enum class Reset : std::uint8_t { None, Node, Communication };
  NmtState state() const { return state_; }
  // Applies a command; returns the reset the node must perform (after which
  // it calls booted()).
  Reset apply(NmtCommand command);
  void booted() { state_ = NmtState::PreOperational; }
  void set(NmtState s) { state_ = s; }

  bool sdo_allowed() const { return state_ == NmtState::PreOperational || pdo_allowed(); }
  bool pdo_allowed() const { return state_ == NmtState::Operational; }
  bool emcy_allowed() const { return sdo_allowed(); }

 private:
  NmtState state_ = NmtState::BootUp;
};

}  // namespace exodyad::canopen
