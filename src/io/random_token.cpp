#include "io/random_token.hpp"

#include <sys/random.h>

#include <cerrno>
#include <vector>

#include "io/publish.hpp"

namespace platalign {

std::string random_token(std::size_t hex_chars) {
  std::vector<unsigned char> bytes(hex_chars / 2);
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t r = ::getrandom(bytes.data() + got, bytes.size() - got, 0);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) throw OutputError("cannot draw a random name: " + describe_errno(errno));
    got += static_cast<std::size_t>(r);
  }
  static const char* hex = "0123456789abcdef";
  std::string t;
  for (const unsigned char b : bytes) t += std::string{hex[b >> 4], hex[b & 15]};
  return t;
}

}  // namespace platalign
