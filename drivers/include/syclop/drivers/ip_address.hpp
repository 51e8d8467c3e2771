// Numeric IPv4 and IPv6 addresses, as the UDP pose stream's configuration gives them (no name
// resolution: a robot's start-up must not wait for DNS). Kept apart from the UDP driver so that
// the configuration's parser (and its fuzz target) needs nothing else of the drivers.
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdint>
#include <string>

namespace syclop {

// The socket address for `text` and `port`, or false when `text` is not a numeric IPv4
// ("192.168.1.20") or IPv6 ("fd00::20") address.
bool parseIpAddress(const std::string& text, std::uint16_t port, sockaddr_storage* address,
                    socklen_t* length);

// True when `address` is a numeric IPv4 or IPv6 address.
bool isNumericAddress(const std::string& address);

}  // namespace syclop
