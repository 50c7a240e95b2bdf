#pragma once
// Network interfaces of this host (for choosing where DDS runs).

#include <optional>
#include <string>
#include <vector>

namespace omnidp::robot {

struct NetInterface {
  std::string name;  // "lo", "eth0"
  std::string ipv4;  // "127.0.0.1"; empty when the interface has no IPv4 address
  bool up = false;
  bool loopback = false;
  bool multicast = false;  // DDS multicast discovery needs it
};

/// Interfaces with an IPv4 address, in system order.
std::vector<NetInterface> list_interfaces();

/// The G1's own network is 192.168.123.0/24 (its computers .161 and .164): the first interface
/// that is up with an address there, if any.
std::optional<NetInterface> robot_network_interface(const std::vector<NetInterface>& interfaces);

/// IPv4 address of an interface given by name, or the address itself if it is one.
/// Throws std::invalid_argument naming the interface and the available ones.
std::string resolve_interface(const std::string& name_or_address);

}  // namespace omnidp::robot
