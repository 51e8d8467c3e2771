// Numeric IP addresses with inet_pton(3).
#include "syclop/drivers/ip_address.hpp"

#include <arpa/inet.h>

namespace syclop {

bool parseIpAddress(const std::string& text, std::uint16_t port, sockaddr_storage* address,
                    socklen_t* length) {
  *address = {};
  sockaddr_in* v4 = reinterpret_cast<sockaddr_in*>(address);
  if (::inet_pton(AF_INET, text.c_str(), &v4->sin_addr) == 1) {
    v4->sin_family = AF_INET;
    v4->sin_port = htons(port);
    *length = sizeof(sockaddr_in);
    return true;
  }
  sockaddr_in6* v6 = reinterpret_cast<sockaddr_in6*>(address);
  if (::inet_pton(AF_INET6, text.c_str(), &v6->sin6_addr) == 1) {
    v6->sin6_family = AF_INET6;
    v6->sin6_port = htons(port);
    *length = sizeof(sockaddr_in6);
    return true;
  }
  return false;
}

bool isNumericAddress(const std::string& address) {
  sockaddr_storage storage;
  socklen_t length = 0;
  return parseIpAddress(address, 1, &storage, &length);
}

}  // namespace syclop
